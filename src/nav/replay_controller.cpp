#include "divsnav/nav/replay_controller.h"

namespace divsnav::nav {

const char* toString(ReplayState state) {
  switch (state) {
    case ReplayState::kIdle:
      return "idle";
    case ReplayState::kFilling:
      return "filling";
    case ReplayState::kTracking:
      return "tracking";
    case ReplayState::kManeuver:
      return "maneuver";
    case ReplayState::kPaused:
      return "paused";
    case ReplayState::kFinished:
      return "finished";
  }
  return "?";
}

ReplayFrameInfo toFrameInfo(const msg::DriftEstimate& estimate, ReplayState state) {
  ReplayFrameInfo info;
  info.refused = estimate.use == msg::FrameUse::kRefused;
  info.selected = estimate.use == msg::FrameUse::kDiscardedManeuver ||
                  estimate.use == msg::FrameUse::kDiscardedTurn ||
                  estimate.use == msg::FrameUse::kPushed;
  info.pushed = estimate.use == msg::FrameUse::kPushed;
  info.estimate = info.pushed && estimate.status == msg::EstimateStatus::kEstimate;
  info.no_estimate = info.pushed && estimate.status == msg::EstimateStatus::kNoEstimate;
  if (info.estimate) {
    info.teach_index = estimate.teach_index;
    info.shift_columns = estimate.shift_columns;
    info.confidence = estimate.confidence;
    info.delta_theta_deg = estimate.delta_theta_deg;
    info.delta_y_m = estimate.delta_y_m;
    info.ground_valid = estimate.ground_valid;
    info.ground_lateral_m = estimate.ground_lateral_m;
    info.ground_confidence = estimate.ground_confidence;
  }
  info.low_confidence = estimate.low_confidence;
  info.state = state;
  return info;
}

std::optional<std::string> ReplayController::configure(const core::DivsParams& divs,
                                                       const NavParams& nav, int width,
                                                       int height) {
  started_ = false;
  if (auto error = estimation_.configure(divs, nav, width, height)) {
    return error;
  }
  return driving_.configure(divs, nav);
}

bool ReplayController::start(const Route* route, const msg::Odometry& origin,
                             std::optional<double> start_heading_rad) {
  started_ = false;
  driving_.stop();
  if (!estimation_.start(route, origin)) {
    return false;
  }
  driving_.start(route, origin, estimation_.groundSteers(), start_heading_rad);
  started_ = true;
  return true;
}

ReplayState ReplayController::state() const {
  if (!started_) {
    return ReplayState::kIdle;
  }
  switch (driving_.state()) {
    case DrivingState::kIdle:
      return ReplayState::kIdle;
    case DrivingState::kFinished:
      return ReplayState::kFinished;
    case DrivingState::kManeuver:
      return ReplayState::kManeuver;
    case DrivingState::kDriving:
      break;
  }
  if (driving_.feedback().time_zero_epoch != estimation_.timeZeroEpoch()) {
    return ReplayState::kFilling;  // a time zero the next frame starts
  }
  switch (estimation_.state()) {
    case EstimationState::kIdle:
      return ReplayState::kIdle;
    case EstimationState::kFilling:
      return ReplayState::kFilling;
    case EstimationState::kTracking:
      return ReplayState::kTracking;
    case EstimationState::kPaused:
      return ReplayState::kPaused;
  }
  return ReplayState::kIdle;
}

ReplayFrameInfo ReplayController::onFrame(const FrameInput& frame) {
  if (!started_) {
    last_estimate_ = msg::DriftEstimate{};
    last_estimate_.timestamp_ns = frame.meta.timestamp_ns;
    return toFrameInfo(last_estimate_, ReplayState::kIdle);
  }
  const std::int64_t now_ns = frame.meta.timestamp_ns;
  estimation_.step(driving_.feedback());
  last_estimate_ = estimation_.step(frame, now_ns);
  const int maneuvers = driving_.maneuverCount();
  (void)driving_.step(last_estimate_, now_ns);
  ReplayFrameInfo info = toFrameInfo(last_estimate_, state());
  info.maneuver_started = driving_.maneuverCount() != maneuvers;
  return info;
}

ReplayFrameInfo ReplayController::onFrame(const core::ImageView& frame,
                                          const msg::Odometry& odometry) {
  return onFrame(makeFrameInput(frame, odometry.timestamp_ns, odometry));
}

msg::Twist ReplayController::command(const msg::Odometry& odometry) {
  if (!started_) {
    return {};
  }
  return driving_.step(odometry, odometry.timestamp_ns).twist;
}

}  // namespace divsnav::nav
