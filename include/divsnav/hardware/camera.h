#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "divsnav/core/image_view.h"
#include "divsnav/hardware/status.h"

namespace divsnav::hw {

/// \brief One captured grayscale frame, borrowed from the camera.
struct CameraFrame {
  core::ImageView image;          ///< 8-bit gray; valid until the next read() or deactivate()
  std::int64_t timestamp_ns = 0;  ///< capture time, CLOCK_MONOTONIC, nanoseconds
  std::uint64_t sequence = 0;     ///< driver frame counter; gaps mean dropped frames
};

/// \brief A source of grayscale frames: a V4L2 webcam on the robot, a rendered world in the
/// simulator. The navigation code never knows which it has.
///
/// Lifecycle (see Lifecycle): configure() opens the device and negotiates the format;
/// activate() starts streaming; read() waits for the next frame; deactivate() stops; cleanup()
/// closes. read() is real-time safe in every backend (no allocation after activate()).
class Camera {
 public:
  Camera() = default;
  virtual ~Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;
  Camera(Camera&&) = delete;
  Camera& operator=(Camera&&) = delete;
  [[nodiscard]] virtual Status configure() = 0;
  [[nodiscard]] virtual Status activate() = 0;
  /// \brief Waits up to \a timeout_ms for a frame. kTimeout on a stall, kDisconnected on unplug.
  [[nodiscard]] virtual Status read(CameraFrame& frame, int timeout_ms) = 0;
  /// \brief As read(), but the frame's pixels go into \a out (packed rows) and frame.image
  /// views it: the one pass over the pixels (the gray conversion of YUYV or MJPEG, or the copy
  /// out of a GREY driver buffer, which the driver then has back at once). A frame larger than
  /// \a out is left where read() leaves it. The default reads, then copies. Real-time safe.
  [[nodiscard]] virtual Status readInto(CameraFrame& frame, int timeout_ms,
                                        std::span<std::uint8_t> out);
  [[nodiscard]] virtual Status deactivate() = 0;
  virtual void cleanup() = 0;
  /// \brief Negotiated output size, pixels (valid after configure()).
  [[nodiscard]] virtual int width() const = 0;
  [[nodiscard]] virtual int height() const = 0;
  /// \brief Human-readable reason of the last kError / kDisconnected.
  [[nodiscard]] virtual const std::string& lastError() const = 0;
};

inline Status Camera::readInto(CameraFrame& frame, int timeout_ms, std::span<std::uint8_t> out) {
  const Status s = read(frame, timeout_ms);
  const auto width = static_cast<std::size_t>(frame.image.width);
  const auto height = static_cast<std::size_t>(frame.image.height);
  if (s != Status::kOk || !frame.image.valid() || out.size() < width * height) {
    return s;
  }
  for (std::size_t y = 0; y < height; ++y) {
    std::memcpy(out.data() + y * width, frame.image.row(static_cast<int>(y)), width);
  }
  frame.image = {out.data(), frame.image.width, frame.image.height,
                 static_cast<std::ptrdiff_t>(width)};
  return s;
}

}  // namespace divsnav::hw
