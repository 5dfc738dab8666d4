#include "divsnav/sim/sim_camera.h"

#include <algorithm>
#include <cmath>

namespace divsnav::sim {

SimCamera::SimCamera(Renderer* renderer, const VirtualRobot* robot, double fps)
    : renderer_(renderer),
      robot_(robot),
      period_ns_(fps > 0.0 ? static_cast<std::int64_t>(std::llround(1e9 / fps)) : 0) {}

hw::Status SimCamera::configure() {
  if (lifecycle_ != hw::Lifecycle::kUnconfigured) {
    last_error_ = "configure() called twice";
    return hw::Status::kError;
  }
  if (renderer_ == nullptr || robot_ == nullptr || !renderer_->configured()) {
    last_error_ = "the simulated camera needs a configured renderer and a robot";
    return hw::Status::kError;
  }
  if (period_ns_ <= 0) {
    last_error_ = "the simulated camera needs a frame rate above 0";
    return hw::Status::kError;
  }
  width_ = renderer_->camera().width;
  height_ = renderer_->camera().height;
  buffer_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0);
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

hw::Status SimCamera::activate() {
  if (lifecycle_ != hw::Lifecycle::kInactive) {
    last_error_ = "activate() needs a configured, inactive camera";
    return hw::Status::kError;
  }
  next_frame_ns_ = robot_->timeNs();
  lifecycle_ = hw::Lifecycle::kActive;
  return hw::Status::kOk;
}

hw::Status SimCamera::read(hw::CameraFrame& frame, int /*timeout_ms*/) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    last_error_ = "read() on an inactive camera";
    return hw::Status::kError;
  }
  const std::int64_t now = robot_->timeNs();
  if (now < next_frame_ns_) {
    return hw::Status::kTimeout;
  }
  next_frame_ns_ += period_ns_;
  if (fault_ == Fault::kBlank) {
    std::fill(buffer_.begin(), buffer_.end(), std::uint8_t{0});
  } else if (fault_ == Fault::kNone &&
             !renderer_->render(robot_->pose(), static_cast<double>(now) * 1e-9, buffer_)) {
    last_error_ = "the renderer refused the frame";
    return hw::Status::kError;
  }  // kFrozen: the buffer keeps the last frame
  frame.image = core::ImageView{buffer_.data(), width_, height_, width_};
  frame.timestamp_ns = now;
  frame.sequence = sequence_++;
  return hw::Status::kOk;
}

hw::Status SimCamera::deactivate() {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    last_error_ = "deactivate() on an inactive camera";
    return hw::Status::kError;
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void SimCamera::cleanup() {
  buffer_.clear();
  buffer_.shrink_to_fit();
  lifecycle_ = hw::Lifecycle::kUnconfigured;
}

}  // namespace divsnav::sim
