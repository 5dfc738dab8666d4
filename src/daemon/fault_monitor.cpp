#include "divsnav/daemon/fault_monitor.h"

#include <algorithm>

namespace divsnav::daemon {

using msg::FaultKind;

void FaultMonitor::start(std::int64_t now_ns) {
  start_ns_ = now_ns;
  active_ = 0;
  onset_ns_.fill(0);
  reason_.fill(nullptr);
}

std::int64_t FaultMonitor::staleOnset(std::int64_t now_ns, std::int64_t last_ns,
                                      std::int64_t limit_ns) const {
  if (last_ns == 0 || last_ns < start_ns_) {
    // Never heard since the start: stale once the grace is over.
    const std::int64_t grace_end = start_ns_ + limits_.startup_grace_ns;
    return now_ns >= grace_end ? grace_end : 0;
  }
  const std::int64_t onset = last_ns + limit_ns;
  return now_ns > onset ? onset : 0;
}

bool FaultMonitor::set(FaultKind kind, bool on, std::int64_t onset_ns, const char* reason) {
  const std::size_t i = index(kind);
  if (!on) {
    active_ &= ~bit(kind);
    return false;
  }
  if ((active_ & bit(kind)) != 0) {
    return false;
  }
  active_ |= bit(kind);
  onset_ns_[i] = onset_ns;
  reason_[i] = reason;
  return true;
}

std::uint32_t FaultMonitor::evaluate(const FaultInputs& in) {
  const std::uint32_t before = active_;
  const std::int64_t camera = staleOnset(in.now_ns, in.last_frame_ns, limits_.camera_stale_ns);
  set(FaultKind::kCameraStale, camera != 0, camera,
      in.last_frame_ns == 0 ? "no camera frame since the start" : "camera frames stopped");
  const std::int64_t odometry =
      staleOnset(in.now_ns, in.last_odometry_ns, limits_.odometry_stale_ns);
  set(FaultKind::kOdometryStale, odometry != 0, odometry,
      in.last_odometry_ns == 0 ? "no encoder report since the start" : "encoder reports stopped");
  const std::int64_t heartbeat =
      staleOnset(in.now_ns, in.last_heartbeat_ns, limits_.heartbeat_timeout_ns);
  set(FaultKind::kHeartbeatLost, heartbeat != 0, heartbeat,
      in.last_heartbeat_ns == 0 ? "no firmware heartbeat since the start"
                                : "firmware heartbeat lost");
  set(FaultKind::kBusOff, in.bus_off_since_ns != 0, in.bus_off_since_ns,
      "CAN controller is bus-off");
  // Latched: raised here, cleared only by clearLatched().
  if (in.low_confidence_distance) {
    set(FaultKind::kLowConfidence, true, in.now_ns,
        "no usable drift estimate over the configured distance");
  } else if (in.replay_driving && in.last_usable_estimate_ns != 0 &&
             in.now_ns - in.last_usable_estimate_ns > limits_.low_confidence_ns) {
    set(FaultKind::kLowConfidence, true, in.last_usable_estimate_ns + limits_.low_confidence_ns,
        "no usable drift estimate for the configured time");
  }
  return active_ & ~before;
}

void FaultMonitor::clearLatched() {
  active_ &= ~bit(FaultKind::kLowConfidence);
}

}  // namespace divsnav::daemon
