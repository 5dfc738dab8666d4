#include "vivid_output.h"

#include <fcntl.h>
#include <linux/v4l2-dv-timings.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace divsnav::test {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

bool setV4l2Control(int fd, const char* name, int value, std::string& error) {
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  while (xioctl(fd, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    if (std::strcmp(q.name, name) == 0) {
      v4l2_control c{};
      c.id = q.id;
      c.value = value;
      if (xioctl(fd, VIDIOC_S_CTRL, &c) < 0) {
        error = std::string("S_CTRL ") + name + ": " + std::strerror(errno);
        return false;
      }
      return true;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  }
  errno = ENOENT;
  error = std::string("no control named ") + name + ": " + std::strerror(errno);
  return false;
}

bool VividOutput::fail(const std::string& what) {
  error_ = what + ": " + std::strerror(errno);
  return false;
}

int openVividNode(std::uint32_t buffer_type, std::uint32_t fourcc, std::string* path,
                  v4l2_pix_format* format, std::string& error) {
  const bool output = buffer_type == V4L2_BUF_TYPE_VIDEO_OUTPUT;
  const char* side = output ? "output" : "capture";
  const auto fail = [&](const std::string& what, int fd) {
    error = std::string(side) + " " + what + ": " + std::strerror(errno);
    if (fd >= 0)
      ::close(fd);
    return -1;
  };
  int node = -1;
  for (int i = 0; i < 16 && node < 0; ++i) {
    const std::string name = "/dev/video" + std::to_string(i);
    const int fd = ::open(name.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
      continue;
    v4l2_capability cap{};
    if (xioctl(fd, VIDIOC_QUERYCAP, &cap) == 0 &&
        std::strcmp(reinterpret_cast<const char*>(cap.driver), "vivid") == 0 &&
        (cap.device_caps & (output ? V4L2_CAP_VIDEO_OUTPUT : V4L2_CAP_VIDEO_CAPTURE)) != 0) {
      node = fd;
      if (path != nullptr)
        *path = name;
      break;
    }
    ::close(fd);
  }
  if (node < 0) {
    error = std::string("no vivid ") + side + " node";
    return -1;
  }
  int index = 0;
  if (xioctl(node, output ? VIDIOC_S_OUTPUT : VIDIOC_S_INPUT, &index) < 0)
    return fail(output ? "S_OUTPUT" : "S_INPUT", node);
  v4l2_dv_timings timings = V4L2_DV_BT_DMT_640X480P60;
  if (xioctl(node, VIDIOC_S_DV_TIMINGS, &timings) < 0)
    return fail("S_DV_TIMINGS", node);
  v4l2_format f{};
  f.type = buffer_type;
  f.fmt.pix.width = VividOutput::kWidth;
  f.fmt.pix.height = VividOutput::kHeight;
  f.fmt.pix.pixelformat = fourcc;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(node, VIDIOC_S_FMT, &f) < 0)
    return fail("S_FMT", node);
  if (f.fmt.pix.pixelformat != fourcc || f.fmt.pix.width != VividOutput::kWidth ||
      f.fmt.pix.height != VividOutput::kHeight) {
    errno = EINVAL;
    return fail("format refused by vivid", node);
  }
  if (format != nullptr)
    *format = f.fmt.pix;
  return node;
}

bool VividOutput::open(std::uint32_t fourcc) {
  close();
  v4l2_pix_format format{};
  fd_ = openVividNode(V4L2_BUF_TYPE_VIDEO_OUTPUT, fourcc, nullptr, &format, error_);
  if (fd_ < 0)
    return false;
  bytes_per_line_ = format.bytesperline;
  size_image_ = format.sizeimage;
  v4l2_requestbuffers request{};
  request.count = 3;
  request.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  request.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &request) < 0)
    return fail("output REQBUFS");
  for (std::uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer vb{};
    vb.index = i;
    vb.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    vb.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &vb) < 0)
      return fail("output QUERYBUF");
    void* p = ::mmap(nullptr, vb.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, vb.m.offset);
    if (p == MAP_FAILED)
      return fail("output mmap");
    maps_.push_back(static_cast<std::uint8_t*>(p));
    lengths_.push_back(vb.length);
    free_.push_back(true);
  }
  return true;
}

bool VividOutput::show(const std::vector<std::uint8_t>& image) {
  if (fd_ < 0) {
    errno = EBADF;
    return fail("show() before open()");
  }
  const std::size_t row_bytes = image.size() / kHeight;
  // Take back the buffers vivid has finished with; wait for one when none is free.
  for (int attempt = 0; attempt < 100; ++attempt) {
    v4l2_buffer vb{};
    vb.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    vb.memory = V4L2_MEMORY_MMAP;
    while (xioctl(fd_, VIDIOC_DQBUF, &vb) == 0)
      free_[vb.index] = true;
    bool any = false;
    for (bool f : free_)
      any = any || f;
    if (any)
      break;
    pollfd p{fd_, POLLOUT, 0};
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
    if (xioctl(fd_, VIDIOC_QBUF, &vb) < 0)
      return fail("output QBUF");
    free_[i] = false;
    if (!streaming_) {
      int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
      if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0)
        return fail("output STREAMON");
      streaming_ = true;
    }
    return true;
  }
  errno = EBUSY;
  return fail("no free output buffer");
}

bool VividOutput::setControl(const char* name, int value) {
  return setV4l2Control(fd_, name, value, error_);
}

void VividOutput::close() {
  for (std::size_t i = 0; i < maps_.size(); ++i)
    ::munmap(maps_[i], lengths_[i]);
  maps_.clear();
  lengths_.clear();
  free_.clear();
  streaming_ = false;
  if (fd_ >= 0)
    ::close(fd_);
  fd_ = -1;
}

}  // namespace divsnav::test
