#include "divsnav/hardware/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "divsnav/common/clock.h"
#include "scope_exit.h"

namespace divsnav::hw {
namespace {

/// ioctl() that retries on EINTR. \return 0, or the errno value.
[[nodiscard]] int xioctl(int fd, unsigned long request, void* arg) {
  int r = -1;
  do {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl(2) is a variadic C API.
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r < 0 ? errno : 0;
}

[[nodiscard]] bool isGoneErrno(int error_number) {
  return error_number == ENODEV || error_number == ENXIO || error_number == ENOENT;
}

/// kDisconnected when \a error_number says the device went away, kError otherwise.
[[nodiscard]] Status errorStatus(int error_number) {
  return isGoneErrno(error_number) ? Status::kDisconnected : Status::kError;
}

/// "/dev/video<N>" for a bare index, the string itself otherwise.
[[nodiscard]] std::string devicePathOf(const std::string& device) {
  const bool index =
      !device.empty() && device.size() < 4 &&
      std::all_of(device.begin(), device.end(), [](char c) { return c >= '0' && c <= '9'; });
  return index ? "/dev/video" + device : device;
}

}  // namespace

V4l2Camera::V4l2Camera(V4l2CameraConfig config) : config_(std::move(config)) {}

V4l2Camera::~V4l2Camera() {
  cleanup();
}

Status V4l2Camera::fail(Status status, const char* what, int error_number) {
  error_ = device_path_.empty() ? config_.device : device_path_;
  error_ += ": ";
  error_ += what;
  if (error_number != 0) {
    error_ += ": ";
    error_ += std::strerror(error_number);
  }
  return status;
}

Status V4l2Camera::configure() {
  if (lifecycle_ != Lifecycle::kUnconfigured) {
    return fail(Status::kError, "configure() called twice (cleanup() first)", 0);
  }
  if (config_.buffer_count < 2 || config_.buffer_count > kMaxBuffers) {
    return fail(Status::kError, "buffer_count must be 2 … 8", 0);
  }
  if (config_.width <= 0 || config_.height <= 0 || config_.fps < 0 || config_.formats.empty()) {
    return fail(Status::kError, "invalid width, height, fps or empty format list", 0);
  }
  const Status status = open();
  if (status != Status::kOk) {
    return status;
  }
  lifecycle_ = Lifecycle::kInactive;
  return Status::kOk;
}

Status V4l2Camera::open() {
  // Any step may fail part-way: the buffers mapped and the fd opened so far go again on the way
  // out, so that every failure below is a plain return.
  ScopeExit undo([this] { release(); });
  if (const Status s = openDevice(); s != Status::kOk) {
    return s;
  }
  if (const Status s = negotiateFormat(); s != Status::kOk) {
    return s;
  }
  negotiateFrameInterval();
  if (const Status s = mapBuffers(); s != Status::kOk) {
    return s;
  }
  if (const Status s = prepareConversion(); s != Status::kOk) {
    return s;
  }
  undo.release();
  return Status::kOk;
}

Status V4l2Camera::openDevice() {
  const std::string path = devicePathOf(config_.device);
  device_path_ = path;
  // by-id names are symlinks; resolve them at every open so a replugged camera is found again.
  if (char* real = ::realpath(path.c_str(), nullptr); real != nullptr) {
    device_path_ = real;
    // realpath() allocates its result with malloc: free() is how it is given back.
    // NOLINTNEXTLINE(cppcoreguidelines-no-malloc,cppcoreguidelines-owning-memory)
    std::free(real);
  }
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
  fd_.reset(::open(device_path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
  if (!fd_.valid()) {
    const int e = errno;
    return fail(errorStatus(e), "open", e);
  }

  v4l2_capability cap{};
  if (int e = xioctl(fd_.get(), VIDIOC_QUERYCAP, &cap); e != 0) {
    return fail(errorStatus(e), "VIDIOC_QUERYCAP", e);
  }
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
    return fail(Status::kError, "not a video capture device with streaming I/O", 0);
  }
  return Status::kOk;
}

Status V4l2Camera::negotiateFormat() {
  // What the device offers.
  std::array<std::uint32_t, 64> offered{};
  std::size_t offered_count = 0;
  for (v4l2_fmtdesc desc{}; offered_count < offered.size(); ++desc.index) {
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_.get(), VIDIOC_ENUM_FMT, &desc) != 0) {
      break;
    }
    offered[offered_count++] = desc.pixelformat;
  }

  // The first preferred format the driver both offers and accepts at S_FMT.
  for (PixelFormat wanted : config_.formats) {
    const PixelFormat one[] = {wanted};
    if (!choosePixelFormat(std::span(offered.data(), offered_count), one)) {
      continue;
    }
    bool chosen = false;
    if (const Status s = tryFormat(wanted, chosen); s != Status::kOk) {
      return s;
    }
    if (chosen) {
      return Status::kOk;
    }
  }
  return fail(Status::kError, "offers none of the configured pixel formats", 0);
}

Status V4l2Camera::tryFormat(PixelFormat wanted, bool& chosen) {
  chosen = false;
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  // The kernel's ABI is a union selected by fmt.type; capture uses its pix member.
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): V4L2 ABI union, no variant.
  v4l2_pix_format& pix = fmt.fmt.pix;
  pix.width = static_cast<std::uint32_t>(config_.width);
  pix.height = static_cast<std::uint32_t>(config_.height);
  pix.pixelformat = fourcc(wanted);
  pix.field = V4L2_FIELD_NONE;
  if (int e = xioctl(fd_.get(), VIDIOC_S_FMT, &fmt); e != 0) {
    if (isGoneErrno(e) || e == EBUSY) {
      return fail(errorStatus(e), "VIDIOC_S_FMT", e);
    }
    return Status::kOk;  // refused: try the next format
  }
  if (pixelFormatFromFourcc(pix.pixelformat) != wanted || pix.width == 0 || pix.height == 0 ||
      pix.width > 16384 || pix.height > 16384) {
    return Status::kOk;
  }
  const int w = static_cast<int>(pix.width);
  const int h = static_cast<int>(pix.height);
  const auto min_bpl = static_cast<std::uint32_t>(wanted == PixelFormat::kYuyv ? 2 * w : w);
  if (wanted != PixelFormat::kMjpeg && pix.bytesperline < min_bpl) {
    return Status::kOk;
  }
  int out_w = w;
  int out_h = h;
  int denominator = 1;
  if (wanted == PixelFormat::kMjpeg) {
    denominator = mjpegScaleDenominator(w, h, config_.width, config_.height);
    out_w = (w + denominator - 1) / denominator;
    out_h = (h + denominator - 1) / denominator;
  }
  // A reopen must give the caller the image it had.
  if (lifecycle_ != Lifecycle::kUnconfigured &&
      (wanted != format_ || out_w != out_width_ || out_h != out_height_)) {
    return fail(Status::kDisconnected, "came back with a different format", 0);
  }
  format_ = wanted;
  cap_width_ = w;
  cap_height_ = h;
  bytes_per_line_ = pix.bytesperline;
  out_width_ = out_w;
  out_height_ = out_h;
  scale_denominator_ = denominator;
  chosen = true;
  return Status::kOk;
}

void V4l2Camera::negotiateFrameInterval() {
  // Ask for 1/fps where the driver lets us, then read back what it uses.
  frame_interval_ns_ = 0;
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_.get(), VIDIOC_G_PARM, &parm) == 0) {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): V4L2 ABI union, no variant.
    v4l2_captureparm& capture = parm.parm.capture;
    if (config_.fps > 0 && (capture.capability & V4L2_CAP_TIMEPERFRAME) != 0) {
      capture.timeperframe = {1, static_cast<std::uint32_t>(config_.fps)};
      (void)xioctl(fd_.get(), VIDIOC_S_PARM, &parm);  // the driver picks the nearest it supports
    }
    const v4l2_fract t = capture.timeperframe;
    if (t.denominator != 0) {
      frame_interval_ns_ = static_cast<std::int64_t>(t.numerator) * 1'000'000'000 / t.denominator;
    }
  }
}

Status V4l2Camera::mapBuffers() {
  v4l2_requestbuffers request{};
  request.count = static_cast<std::uint32_t>(config_.buffer_count);
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  if (int e = xioctl(fd_.get(), VIDIOC_REQBUFS, &request); e != 0) {
    return fail(errorStatus(e), "VIDIOC_REQBUFS", e);
  }
  if (request.count < 2 || request.count > kMaxBuffers) {
    return fail(Status::kError, "driver gave an unusable number of buffers", 0);
  }
  buffer_count_ = static_cast<int>(request.count);
  for (int i = 0; i < buffer_count_; ++i) {
    v4l2_buffer vb{};
    vb.index = static_cast<std::uint32_t>(i);
    vb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    vb.memory = V4L2_MEMORY_MMAP;
    if (int e = xioctl(fd_.get(), VIDIOC_QUERYBUF, &vb); e != 0) {
      return fail(errorStatus(e), "VIDIOC_QUERYBUF", e);
    }
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-union-access): kernel ABI union, no variant.
    void* p = ::mmap(nullptr, vb.length, PROT_READ, MAP_SHARED, fd_.get(), vb.m.offset);
    if (p == MAP_FAILED) {
      const int e = errno;
      return fail(Status::kError, "mmap", e);
    }
    buffers_[static_cast<std::size_t>(i)] = {static_cast<std::uint8_t*>(p), vb.length};
  }
  if (format_ == PixelFormat::kGrey &&
      buffers_[0].length <
          static_cast<std::size_t>(bytes_per_line_) * static_cast<std::size_t>(cap_height_ - 1) +
              static_cast<std::size_t>(cap_width_)) {
    return fail(Status::kError, "driver buffers are smaller than the image", 0);
  }
  return Status::kOk;
}

Status V4l2Camera::prepareConversion() {
  if (format_ != PixelFormat::kGrey) {
    gray_.resize(static_cast<std::size_t>(out_width_) * static_cast<std::size_t>(out_height_));
  }
  if (format_ == PixelFormat::kMjpeg && !decoder_.init()) {
    return fail(Status::kError, decoder_.lastError().c_str(), 0);
  }
  return Status::kOk;
}

void V4l2Camera::release() {
  for (int i = 0; i < buffer_count_; ++i) {
    Buffer& b = buffers_[static_cast<std::size_t>(i)];
    if (b.data != nullptr) {
      ::munmap(b.data, b.length);
    }
    b = {};
  }
  buffer_count_ = 0;
  held_index_ = -1;
  fd_.reset();
}

Status V4l2Camera::startStreaming() {
  for (int i = 0; i < buffer_count_; ++i) {
    v4l2_buffer vb{};
    vb.index = static_cast<std::uint32_t>(i);
    vb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    vb.memory = V4L2_MEMORY_MMAP;
    if (int e = xioctl(fd_.get(), VIDIOC_QBUF, &vb); e != 0) {
      return isGoneErrno(e) ? deviceGone(e) : fail(Status::kError, "VIDIOC_QBUF", e);
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (int e = xioctl(fd_.get(), VIDIOC_STREAMON, &type); e != 0) {
    return isGoneErrno(e) ? deviceGone(e) : fail(Status::kError, "VIDIOC_STREAMON", e);
  }
  held_index_ = -1;
  have_sequence_ = false;
  return Status::kOk;
}

Status V4l2Camera::activate() {
  if (lifecycle_ == Lifecycle::kActive) {
    return Status::kOk;
  }
  if (lifecycle_ != Lifecycle::kInactive) {
    return fail(Status::kError, "activate() before configure()", 0);
  }
  if (!fd_.valid()) {  // went away while inactive
    if (const Status s = open(); s != Status::kOk) {
      return s;
    }
  }
  const Status s = startStreaming();
  if (s == Status::kDisconnected) {
    // startStreaming() released the device; active but disconnected, read() reopens.
    lifecycle_ = Lifecycle::kActive;
    return s;
  }
  if (s != Status::kOk) {
    return s;
  }
  lifecycle_ = Lifecycle::kActive;
  disconnected_ = false;
  return Status::kOk;
}

Status V4l2Camera::deviceGone(int error_number) {
  ++stats_.disconnects;
  release();  // give the driver its buffers and the node back at once
  disconnected_ = true;
  return fail(Status::kDisconnected, "device gone", error_number);
}

Status V4l2Camera::tryReopen(int timeout_ms) {
  const std::string path = devicePathOf(config_.device);
  if (::access(path.c_str(), F_OK) == 0) {
    Status s = open();
    if (s == Status::kOk) {
      s = startStreaming();
    }
    if (s == Status::kOk) {
      disconnected_ = false;
      ++stats_.reopens;
      return Status::kOk;
    }
    release();
    disconnected_ = true;
  }
  if (timeout_ms > 0) {
    ::poll(nullptr, 0, timeout_ms);  // pace a caller that loops on read()
  }
  return fail(Status::kDisconnected, "device gone", 0);
}

int V4l2Camera::requeueHeld() {
  if (held_index_ < 0) {
    return 0;
  }
  v4l2_buffer vb{};
  vb.index = static_cast<std::uint32_t>(held_index_);
  vb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  vb.memory = V4L2_MEMORY_MMAP;
  held_index_ = -1;
  return xioctl(fd_.get(), VIDIOC_QBUF, &vb);
}

Status V4l2Camera::read(CameraFrame& frame, int timeout_ms) {
  return readFrame(frame, timeout_ms, nullptr);
}

Status V4l2Camera::readInto(CameraFrame& frame, int timeout_ms, std::span<std::uint8_t> out) {
  const std::size_t need =
      static_cast<std::size_t>(out_width_) * static_cast<std::size_t>(out_height_);
  return readFrame(frame, timeout_ms, need > 0 && out.size() >= need ? out.data() : nullptr);
}

Status V4l2Camera::readFrame(CameraFrame& frame, int timeout_ms, std::uint8_t* out) {
  if (lifecycle_ != Lifecycle::kActive) {
    return fail(Status::kError, "read() while not active", 0);
  }
  if (disconnected_) {
    if (const Status s = tryReopen(timeout_ms); s != Status::kOk) {
      return s;
    }
  }
  if (int e = requeueHeld(); e != 0) {
    return isGoneErrno(e) ? deviceGone(e) : fail(Status::kError, "VIDIOC_QBUF", e);
  }

  const std::int64_t deadline_ns =
      common::monotonicNowNs() + static_cast<std::int64_t>(std::max(timeout_ms, 0)) * 1'000'000;
  for (;;) {
    const std::int64_t left_ns = deadline_ns - common::monotonicNowNs();
    const int wait_ms = left_ns <= 0 ? 0 : static_cast<int>((left_ns + 999'999) / 1'000'000);
    pollfd p{fd_.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, wait_ms);
    if (r < 0) {
      if (errno == EINTR) {
        continue;
      }
      return fail(Status::kError, "poll", errno);
    }
    if (r == 0) {
      ++stats_.timeouts;
      return Status::kTimeout;
    }
    v4l2_buffer vb{};
    vb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    vb.memory = V4L2_MEMORY_MMAP;
    if (int e = xioctl(fd_.get(), VIDIOC_DQBUF, &vb); e != 0) {
      if (isGoneErrno(e)) {
        return deviceGone(e);
      }
      if (e == EAGAIN && (p.revents & (POLLERR | POLLHUP)) == 0) {
        continue;
      }
      if (e == EAGAIN) {
        return fail(Status::kError, "poll reports an error", 0);
      }
      return fail(Status::kError, "VIDIOC_DQBUF", e);
    }
    if (vb.index >= static_cast<std::uint32_t>(buffer_count_)) {
      return fail(Status::kError, "driver returned an unknown buffer", 0);
    }
    const Buffer& buffer = buffers_[vb.index];
    held_index_ = static_cast<int>(vb.index);

    // Frame numbering: the driver's 32-bit counter widened to 64 bits (modulo arithmetic takes
    // wraps in its stride); gaps are dropped frames. The output is strictly increasing: a
    // counter that repeats or steps back (vivid does under load), or restarts at a reopen, is
    // continued from the last frame.
    std::uint64_t number = vb.sequence;
    if (have_sequence_) {
      const std::uint32_t step = vb.sequence - last_sequence_;
      if (step == 0 || step > 0x8000'0000u) {
        number = last_number_ + 1;
      } else {
        number = last_number_ + step;
        stats_.dropped += step - 1;
      }
    } else if (numbered_) {
      number = last_number_ + 1;
    }
    have_sequence_ = true;
    numbered_ = true;
    last_sequence_ = vb.sequence;
    last_number_ = number;

    const std::size_t used = std::min<std::size_t>(vb.bytesused, buffer.length);
    bool usable = (vb.flags & V4L2_BUF_FLAG_ERROR) == 0;
    if (format_ == PixelFormat::kGrey) {
      const std::size_t need =
          static_cast<std::size_t>(bytes_per_line_) * static_cast<std::size_t>(cap_height_ - 1) +
          static_cast<std::size_t>(cap_width_);
      usable = usable && used >= need;
      frame.image = {buffer.data, cap_width_, cap_height_, bytes_per_line_};
      if (usable && out != nullptr && cap_width_ == out_width_ && cap_height_ == out_height_) {
        const auto width = static_cast<std::size_t>(out_width_);
        for (int y = 0; y < out_height_; ++y) {
          std::memcpy(out + static_cast<std::size_t>(y) * width, frame.image.row(y), width);
        }
        frame.image = {out, out_width_, out_height_, out_width_};
      }
    } else if (format_ == PixelFormat::kYuyv) {
      const std::size_t need =
          static_cast<std::size_t>(bytes_per_line_) * static_cast<std::size_t>(cap_height_ - 1) +
          2 * static_cast<std::size_t>(cap_width_);
      usable = usable && used >= need;
      std::uint8_t* gray = out != nullptr ? out : gray_.data();
      if (usable) {
        yuyvToGray(buffer.data, bytes_per_line_, gray, out_width_, out_width_, out_height_);
      }
      frame.image = {gray, out_width_, out_height_, out_width_};
    } else {
      std::uint8_t* gray = out != nullptr ? out : gray_.data();
      if (usable && !decoder_.decode(buffer.data, used, scale_denominator_, gray, out_width_,
                                     out_width_, out_height_)) {
        ++stats_.decode_errors;
        usable = false;
      }
      frame.image = {gray, out_width_, out_height_, out_width_};
    }
    if (format_ != PixelFormat::kGrey || !usable || frame.image.data == out) {
      // Converted (or unusable): the driver may have the buffer back right away.
      if (int e = requeueHeld(); e != 0) {
        return isGoneErrno(e) ? deviceGone(e) : fail(Status::kError, "VIDIOC_QBUF", e);
      }
    }
    if (!usable) {
      continue;
    }

    if ((vb.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
      frame.timestamp_ns = static_cast<std::int64_t>(vb.timestamp.tv_sec) * 1'000'000'000 +
                           static_cast<std::int64_t>(vb.timestamp.tv_usec) * 1'000;
    } else {
      frame.timestamp_ns = common::monotonicNowNs();
    }
    frame.sequence = number;
    ++stats_.frames;
    return Status::kOk;
  }
}

Status V4l2Camera::deactivate() {
  if (lifecycle_ != Lifecycle::kActive) {
    return Status::kOk;
  }
  lifecycle_ = Lifecycle::kInactive;
  held_index_ = -1;
  if (disconnected_ || !fd_.valid()) {
    disconnected_ = false;
    return Status::kOk;
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (int e = xioctl(fd_.get(), VIDIOC_STREAMOFF, &type); e != 0) {
    if (isGoneErrno(e)) {
      (void)deviceGone(e);
      disconnected_ = false;
      return Status::kDisconnected;
    }
    return fail(Status::kError, "VIDIOC_STREAMOFF", e);
  }
  return Status::kOk;
}

void V4l2Camera::cleanup() {
  if (lifecycle_ == Lifecycle::kActive) {
    (void)deactivate();
  }
  release();
  disconnected_ = false;
  lifecycle_ = Lifecycle::kUnconfigured;
}

}  // namespace divsnav::hw
