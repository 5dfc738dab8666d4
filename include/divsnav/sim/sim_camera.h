#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "divsnav/hardware/camera.h"
#include "divsnav/sim/renderer.h"
#include "divsnav/sim/robot_model.h"

namespace divsnav::sim {

/// \brief The simulated webcam: a hw::Camera that renders the world from the virtual robot's
/// true pose at a fixed frame rate of simulation time.
///
/// read() returns a new frame once the robot's simulation time has reached the next frame
/// time (rendered at the current pose, timestamped with the frame time) and kTimeout otherwise
/// — the simulation is stepped, so it never waits. The frame buffer is allocated in
/// configure(); read() is allocation-free (the renderer's render() is too).
/// Lifecycle as hw::Lifecycle. Not thread-safe.
class SimCamera final : public hw::Camera {
 public:
  /// \brief What the camera delivers instead of the scene (fault injection).
  enum class Fault {
    kNone,
    kFrozen,  ///< the last frame again, with new timestamps (a stalled camera)
    kBlank,   ///< a black frame (lens cap, darkness)
  };
  /// \param[in] renderer configured renderer (borrowed). \param[in] robot pose source (borrowed).
  SimCamera(Renderer* renderer, const VirtualRobot* robot, double fps);
  SimCamera(const SimCamera&) = delete;
  SimCamera& operator=(const SimCamera&) = delete;

  [[nodiscard]] hw::Status configure() override;
  [[nodiscard]] hw::Status activate() override;
  [[nodiscard]] hw::Status read(hw::CameraFrame& frame, int timeout_ms) override;
  [[nodiscard]] hw::Status deactivate() override;
  void cleanup() override;
  [[nodiscard]] int width() const override { return width_; }
  [[nodiscard]] int height() const override { return height_; }
  [[nodiscard]] const std::string& lastError() const override { return last_error_; }

  /// \brief Delivers \a fault from the next frame on (kNone: the scene again). Real-time safe.
  void setFault(Fault fault) { fault_ = fault; }
  [[nodiscard]] Fault fault() const { return fault_; }
  /// \brief Simulation time of the next frame, nanoseconds.
  [[nodiscard]] std::int64_t nextFrameNs() const { return next_frame_ns_; }
  /// \brief The pixels of the last frame (width × height, row-major).
  [[nodiscard]] std::span<const std::uint8_t> pixels() const { return buffer_; }

 private:
  Renderer* renderer_;
  const VirtualRobot* robot_;
  std::int64_t period_ns_;
  std::int64_t next_frame_ns_ = 0;
  std::uint64_t sequence_ = 0;
  Fault fault_ = Fault::kNone;
  int width_ = 0;
  int height_ = 0;
  hw::Lifecycle lifecycle_ = hw::Lifecycle::kUnconfigured;
  std::vector<std::uint8_t> buffer_;
  std::string last_error_;
};

}  // namespace divsnav::sim
