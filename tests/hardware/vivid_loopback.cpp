#include "vivid_loopback.h"

#include <linux/videodev2.h>
#include <unistd.h>

#include <cstdlib>

namespace divsnav::test {

bool VividLoopback::open(std::uint32_t fourcc) {
  close();
  capture_fd_ = openVividNode(V4L2_BUF_TYPE_VIDEO_CAPTURE, fourcc, &capture_path_, nullptr, error_);
  if (capture_fd_ < 0)
    return false;
  if (!output_.open(fourcc)) {
    error_ = output_.error();
    return false;
  }
  return setControl("Loop Video", 1) && setControl("OSD Text Mode", 2);
}

bool VividLoopback::show(const std::vector<std::uint8_t>& image) {
  if (!output_.show(image)) {
    error_ = output_.error();
    return false;
  }
  return true;
}

bool VividLoopback::setControl(const char* name, int value) {
  return setV4l2Control(capture_fd_, name, value, error_);
}

void VividLoopback::close() {
  output_.close();
  if (capture_fd_ >= 0)
    ::close(capture_fd_);
  capture_fd_ = -1;
}

bool reloadVivid(std::string& error) {
  const char* opts = std::getenv("DIVSNAV_VIVID_OPTS");
  if (opts == nullptr) {
    error = "DIVSNAV_VIVID_OPTS not set: not in the kernel-test guest?";
    return false;
  }
  // The nodes go only when the last user has closed them; give it a moment.
  int rc = -1;
  for (int attempt = 0; attempt < 50 && rc != 0; ++attempt) {
    rc = std::system("rmmod vivid 2>/dev/null");
    if (rc != 0)
      ::usleep(100'000);
  }
  if (rc != 0) {
    error = "rmmod vivid kept failing (a node still open?)";
    return false;
  }
  const std::string load = std::string("modprobe vivid ") + opts;
  if (std::system(load.c_str()) != 0) {
    error = "'" + load + "' failed";
    return false;
  }
  return true;
}

}  // namespace divsnav::test
