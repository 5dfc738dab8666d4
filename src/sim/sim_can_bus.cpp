#include "divsnav/sim/sim_can_bus.h"

namespace divsnav::sim {

bool CanFrameQueue::push(const hw::CanFrame& frame) {
  if (size_ == kCapacity) {
    ++dropped_;
    return false;
  }
  frames_[(head_ + size_) % kCapacity] = frame;
  ++size_;
  return true;
}

bool CanFrameQueue::pop(hw::CanFrame& frame) {
  if (size_ == 0) {
    return false;
  }
  frame = frames_[head_];
  head_ = (head_ + 1) % kCapacity;
  --size_;
  return true;
}

hw::Status SimCanBus::configure() {
  if (lifecycle_ != hw::Lifecycle::kUnconfigured) {
    last_error_ = "configure() called twice";
    return hw::Status::kError;
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

hw::Status SimCanBus::activate() {
  if (lifecycle_ != hw::Lifecycle::kInactive) {
    last_error_ = "activate() needs a configured, inactive bus";
    return hw::Status::kError;
  }
  to_host_.clear();
  lifecycle_ = hw::Lifecycle::kActive;
  return hw::Status::kOk;
}

hw::Status SimCanBus::read(hw::CanFrame& frame, int /*timeout_ms*/) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    last_error_ = "read() on an inactive bus";
    return hw::Status::kError;
  }
  return to_host_.pop(frame) ? hw::Status::kOk : hw::Status::kTimeout;
}

hw::Status SimCanBus::write(const hw::CanFrame& frame) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    last_error_ = "write() on an inactive bus";
    return hw::Status::kError;
  }
  if (frame.dlc > 8) {
    last_error_ = "frame with a DLC above 8";
    return hw::Status::kError;
  }
  if (!to_firmware_.push(frame)) {
    last_error_ = "transmit queue full";
    return hw::Status::kError;
  }
  return hw::Status::kOk;
}

hw::Status SimCanBus::deactivate() {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    last_error_ = "deactivate() on an inactive bus";
    return hw::Status::kError;
  }
  lifecycle_ = hw::Lifecycle::kInactive;
  return hw::Status::kOk;
}

void SimCanBus::cleanup() {
  to_host_.clear();
  to_firmware_.clear();
  lifecycle_ = hw::Lifecycle::kUnconfigured;
}

void SimCanBus::pushToHost(const hw::CanFrame& frame) {
  if (lifecycle_ != hw::Lifecycle::kActive) {
    ++unheard_;
    return;
  }
  (void)to_host_.push(frame);
}

}  // namespace divsnav::sim
