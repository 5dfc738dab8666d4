#include "vivid_loopback.h"

#include <fcntl.h>
#include <linux/v4l2-dv-timings.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace divsnav::test {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

}  // namespace

bool VividLoopback::fail(const std::string& what) {
  error_ = what + ": " + std::strerror(errno);
  return false;
}

bool VividLoopback::open(std::uint32_t fourcc) {
  close();
  std::string output_path;
  for (int i = 0; i < 16; ++i) {
    const std::string path = "/dev/video" + std::to_string(i);
    const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
      continue;
    v4l2_capability cap{};
    if (xioctl(fd, VIDIOC_QUERYCAP, &cap) == 0 &&
        std::strcmp(reinterpret_cast<const char*>(cap.driver), "vivid") == 0) {
      if ((cap.device_caps & V4L2_CAP_VIDEO_CAPTURE) != 0 && capture_fd_ < 0) {
        capture_fd_ = fd;
        capture_path_ = path;
        continue;
      }
      if ((cap.device_caps & V4L2_CAP_VIDEO_OUTPUT) != 0 && output_fd_ < 0) {
        output_fd_ = fd;
        output_path = path;
        continue;
      }
    }
    ::close(fd);
  }
  if (capture_fd_ < 0 || output_fd_ < 0) {
    errno = ENODEV;
    return fail("no vivid capture + output node pair");
  }
  int input = 0;
  int output = 0;
  if (xioctl(capture_fd_, VIDIOC_S_INPUT, &input) < 0)
    return fail("S_INPUT");
  if (xioctl(output_fd_, VIDIOC_S_OUTPUT, &output) < 0)
    return fail("S_OUTPUT");
  v4l2_dv_timings timings = V4L2_DV_BT_DMT_640X480P60;
  if (xioctl(capture_fd_, VIDIOC_S_DV_TIMINGS, &timings) < 0)
    return fail("capture S_DV_TIMINGS");
  timings = V4L2_DV_BT_DMT_640X480P60;
  if (xioctl(output_fd_, VIDIOC_S_DV_TIMINGS, &timings) < 0)
    return fail("output S_DV_TIMINGS");
  for (int fd : {capture_fd_, output_fd_}) {
    v4l2_format f{};
    f.type = fd == capture_fd_ ? V4L2_BUF_TYPE_VIDEO_CAPTURE : V4L2_BUF_TYPE_VIDEO_OUTPUT;
    f.fmt.pix.width = kWidth;
    f.fmt.pix.height = kHeight;
    f.fmt.pix.pixelformat = fourcc;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd, VIDIOC_S_FMT, &f) < 0)
      return fail("S_FMT");
    if (f.fmt.pix.pixelformat != fourcc || f.fmt.pix.width != kWidth ||
        f.fmt.pix.height != kHeight) {
      errno = EINVAL;
      return fail("vivid refused the format");
    }
    if (fd == output_fd_) {
      bytes_per_line_ = f.fmt.pix.bytesperline;
      size_image_ = f.fmt.pix.sizeimage;
    }
  }
  if (!setControl("Loop Video", 1))
    return false;
  if (!setControl("OSD Text Mode", 2))
    return false;

  v4l2_requestbuffers request{};
  request.count = 3;
  request.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  request.memory = V4L2_MEMORY_MMAP;
  if (xioctl(output_fd_, VIDIOC_REQBUFS, &request) < 0)
    return fail("output REQBUFS");
  for (std::uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer vb{};
    vb.index = i;
    vb.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    vb.memory = V4L2_MEMORY_MMAP;
    if (xioctl(output_fd_, VIDIOC_QUERYBUF, &vb) < 0)
      return fail("output QUERYBUF");
    void* p =
        ::mmap(nullptr, vb.length, PROT_READ | PROT_WRITE, MAP_SHARED, output_fd_, vb.m.offset);
    if (p == MAP_FAILED)
      return fail("output mmap");
    maps_.push_back(static_cast<std::uint8_t*>(p));
    lengths_.push_back(vb.length);
    free_.push_back(true);
  }
  return true;
}

bool VividLoopback::show(const std::vector<std::uint8_t>& image) {
  if (output_fd_ < 0) {
    errno = EBADF;
    return fail("show() before open()");
  }
  const std::size_t row_bytes = image.size() / kHeight;
  // Take back the buffers vivid has finished with; wait for one when none is free.
  for (int attempt = 0; attempt < 100; ++attempt) {
    v4l2_buffer vb{};
    vb.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    vb.memory = V4L2_MEMORY_MMAP;
    while (xioctl(output_fd_, VIDIOC_DQBUF, &vb) == 0)
      free_[vb.index] = true;
    bool any = false;
    for (bool f : free_)
      any = any || f;
    if (any)
      break;
    pollfd p{output_fd_, POLLOUT, 0};
    ::poll(&p, 1, 20);
  }
  for (std::size_t i = 0; i < maps_.size(); ++i) {
    if (!free_[i])
      continue;
    for (int y = 0; y < kHeight; ++y) {
      std::memcpy(maps_[i] + static_cast<std::size_t>(y) * bytes_per_line_,
                  image.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
    }
    v4l2_buffer vb{};
    vb.index = static_cast<std::uint32_t>(i);
    vb.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    vb.memory = V4L2_MEMORY_MMAP;
    vb.bytesused = size_image_;
    vb.field = V4L2_FIELD_NONE;
    if (xioctl(output_fd_, VIDIOC_QBUF, &vb) < 0)
      return fail("output QBUF");
    free_[i] = false;
    if (!streaming_) {
      int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
      if (xioctl(output_fd_, VIDIOC_STREAMON, &type) < 0)
        return fail("output STREAMON");
      streaming_ = true;
    }
    return true;
  }
  errno = EBUSY;
  return fail("no free output buffer");
}

bool VividLoopback::setControl(const char* name, int value) {
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  while (xioctl(capture_fd_, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    if (std::strcmp(q.name, name) == 0) {
      v4l2_control c{};
      c.id = q.id;
      c.value = value;
      if (xioctl(capture_fd_, VIDIOC_S_CTRL, &c) < 0)
        return fail(std::string("S_CTRL ") + name);
      return true;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  }
  errno = ENOENT;
  return fail(std::string("no control named ") + name);
}

void VividLoopback::close() {
  for (std::size_t i = 0; i < maps_.size(); ++i)
    ::munmap(maps_[i], lengths_[i]);
  maps_.clear();
  lengths_.clear();
  free_.clear();
  streaming_ = false;
  if (capture_fd_ >= 0)
    ::close(capture_fd_);
  if (output_fd_ >= 0)
    ::close(output_fd_);
  capture_fd_ = output_fd_ = -1;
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
