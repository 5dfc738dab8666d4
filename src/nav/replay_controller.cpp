#include "divsnav/nav/replay_controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace divsnav::nav {

namespace {

constexpr double kNsPerS = 1e9;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Manoeuvre: heading gain of the drive towards the goal point, 1/s.
constexpr double kManeuverBearingGain = 3.0;
// Manoeuvre: the drive phase ends this close to the goal point, metres.
constexpr double kManeuverReach_m = 0.02;
// Manoeuvre: gain of the final in-place turn, 1/s, and its smallest turn rate, rad/s.
constexpr double kManeuverTurnGain = 2.0;
constexpr double kManeuverMinTurn_radps = 0.03;
// Continuous mode: largest heading bias the lateral correction may add, radians (10°).
constexpr double kMaxLateralBias_rad = 10.0 * kRadPerDeg;

double clampAbs(double value, double limit) {
  return std::clamp(value, -limit, limit);
}

}  // namespace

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

std::optional<std::string> ReplayController::configure(const core::DivsParams& divs,
                                                       const NavParams& nav, int width,
                                                       int height) {
  if (auto error = core::validate(divs)) {
    return error;
  }
  if (auto error = validate(nav)) {
    return error;
  }
  if (auto error = estimator_.configure(divs, width, height)) {
    return error;
  }
  divs_ = divs;
  nav_ = nav;
  selector_ = core::FrameSelector(divs.selection_distance_m);
  window_offset_rad_.assign(static_cast<std::size_t>(divs.window_frames) + 1, 0.0);
  width_ = width;
  height_ = height;
  if (auto error = ground_.configure(nav.ground, divs, width, height)) {
    return error;
  }
  if (ground_.enabled()) {
    if (auto error = ground_estimator_.configure(nav.ground.bins, divs.correlation_window,
                                                 ground_.binWidth_m(), nav.ground.max_offset_m)) {
      return error;
    }
  }
  ground_teach_.assign(static_cast<std::size_t>(nav.ground.bins), 0.0F);
  focal_px_ = 0.5 * width / std::tan(0.5 * nav.ground.camera_hfov_deg * kRadPerDeg);
  source_column_.assign(static_cast<std::size_t>(width), 0);
  stabilized_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
  configured_ = true;
  state_ = ReplayState::kIdle;
  return std::nullopt;
}

bool ReplayController::start(const Route* route, const OdometrySample& origin) {
  state_ = ReplayState::kIdle;
  if (!configured_) {
    start_refusal_ = "the replay is not configured";
    return false;
  }
  if (route == nullptr || route->empty() || route->vectorCount() == 0) {
    start_refusal_ = "the route is empty (no change vector)";
    return false;
  }
  const RouteParams replay_params{divs_, nav_.ground, width_, height_};
  if (const char* reason = incompatibility(route->params(), replay_params)) {
    start_refusal_ = reason;
    return false;
  }
  if (route->bins() != divs_.bins) {
    start_refusal_ = "d (change-vector bins) differs from the route's";
    return false;
  }
  start_refusal_ = nullptr;
  route_ = route;
  frame_cursor_.reset(route);
  command_cursor_.reset(route);
  origin_ = origin;
  estimator_.restart();
  ground_pending_ = true;
  ground_active_ = nav_.mode == ControlMode::kContinuous && nav_.ground_weight > 0.0 &&
                   ground_.enabled() && route->groundBins() == ground_.bins();
  selector_.reset();
  selection_index_ = 0;
  profile_time_s_ = 0.0;
  profile_time_rate_ = 0.0;
  have_last_command_ = false;
  unusable_distance_m_ = 0.0;
  last_frame_distance_m_ = 0.0;
  low_confidence_ = false;
  window_head_ = 0;
  window_count_ = 0;
  anchor_pending_ = true;
  heading_offset_rad_ = 0.0;
  last_command_turn_radps_ = 0.0;
  maneuver_count_ = 0;
  low_confidence_run_ = 0;
  reacquire_count_ = 0;
  lateral_sum_m_rad_ = 0.0;
  lateral_distance_m_ = 0.0;
  last_distance_m_ = 0.0;
  lateral_locked_ = false;
  lateral_m_ = 0.0;
  state_ = ReplayState::kFilling;
  return true;
}

void ReplayController::timeZero() {
  estimator_.timeZero();
  ground_pending_ = true;
  selector_.reset();
  window_head_ = 0;
  window_count_ = 0;
  anchor_pending_ = true;
  state_ = ReplayState::kFilling;
}

core::ImageView ReplayController::stabilize(const core::ImageView& frame, double delta_rad) {
  const double c = 0.5 * width_;
  for (int u = 0; u < width_; ++u) {
    const double angle = std::atan((u + 0.5 - c) / focal_px_) + delta_rad;
    int source = -1;
    if (std::abs(angle) < 0.5 * std::numbers::pi - 1e-3) {
      source = static_cast<int>(std::floor(c + focal_px_ * std::tan(angle)));
    }
    source_column_[static_cast<std::size_t>(u)] = source >= 0 && source < width_ ? source : -1;
  }
  for (int y = 0; y < height_; ++y) {
    const std::uint8_t* in = frame.row(y);
    std::uint8_t* out = stabilized_.data() + static_cast<std::ptrdiff_t>(y) * width_;
    for (int u = 0; u < width_; ++u) {
      const int source = source_column_[static_cast<std::size_t>(u)];
      out[u] = source >= 0 ? in[source] : 0;
    }
  }
  return core::ImageView{stabilized_.data(), width_, height_, width_};
}

bool ReplayController::turning(double taught_turn_radps) const {
  // Stabilised frames do not see the correction turns; raw ones do.
  const bool stabilized = nav_.mode == ControlMode::kContinuous && nav_.stabilize;
  return std::abs(taught_turn_radps) > nav_.pause_turn_rate_radps ||
         (!stabilized && std::abs(last_command_turn_radps_) > nav_.pause_turn_rate_radps);
}

ReplayFrameInfo ReplayController::onFrame(const core::ImageView& frame,
                                          const OdometrySample& odometry) {
  ReplayFrameInfo info;
  info.state = state_;
  info.low_confidence = low_confidence_;
  if (state_ == ReplayState::kIdle || state_ == ReplayState::kFinished) {
    return info;
  }
  if (!frame.valid() || frame.width != width_ || frame.height != height_) {
    ++refused_frames_;  // never selected, never estimated from: as if it had not come
    info.refused = true;
    return info;
  }
  const double distance_m = odometry.distance_m - origin_.distance_m;
  info.selected = selector_.offer(distance_m);
  if (!info.selected) {
    return info;
  }
  const std::size_t selection_index = selection_index_++;
  const double frame_ds_m = std::max(0.0, distance_m - last_frame_distance_m_);
  last_frame_distance_m_ = distance_m;
  if (state_ == ReplayState::kManeuver) {
    return info;  // frames taken while manoeuvring are discarded (Fig. 6)
  }
  const ProfileCursor::Sample taught = frame_cursor_.at(distance_m);
  if (turning(taught.command.angular_radps)) {
    state_ = ReplayState::kPaused;
    info.state = state_;
    return info;
  }
  if (state_ == ReplayState::kPaused) {
    timeZero();  // the turn is over: a new time zero, then this frame starts the refill
  }

  const Pose2 pose = relative(origin_.pose, odometry.pose);
  const double offset_rad = wrapAngle(pose.theta_rad - taught.pose.theta_rad);
  const bool stabilizing = nav_.mode == ControlMode::kContinuous && nav_.stabilize;
  if (anchor_pending_) {
    anchor_offset_rad_ = offset_rad;
    anchor_pending_ = false;
  }
  const core::ImageView input =
      stabilizing ? stabilize(frame, wrapAngle(offset_rad - anchor_offset_rad_)) : frame;
  const int ring = static_cast<int>(window_offset_rad_.size());
  window_offset_rad_[static_cast<std::size_t>(window_head_)] = offset_rad;
  window_head_ = (window_head_ + 1) % ring;
  window_count_ = std::min(window_count_ + 1, ring);

  core::StepPosition position;
  position.index = selection_index;
  position.time_s = profileTimeAt_s(odometry.timestamp_ns);
  position.distance_m = distance_m;
  // The floor grid is sampled from the raw frame, yawed exactly (by odometry) to a reference
  // heading that stays fixed while the ground stream fills — a moving one would make successive
  // grids differ by a rotation, all change. The reference is the heading the controller takes
  // for the taught one; when that belief moves by more than ground_rebase, the ground stream
  // starts again from the new belief, so L = y + X_g·ψ carries only its residual error ψ.
  if (ground_active_ && (ground_pending_ || std::abs(heading_offset_rad_ - ground_reference_rad_) >
                                                nav_.ground_rebase_deg * kRadPerDeg)) {
    ground_.reset();
    ground_reference_rad_ = heading_offset_rad_;
    ground_pending_ = false;
  }
  const bool ground_ready =
      ground_active_ && ground_.push(frame, wrapAngle(offset_rad - ground_reference_rad_));
  const core::DriftResult result = estimator_.step(input, position, route_->teachRoute());
  info.pushed = true;
  // Usable: an estimate confident enough for this mode to act on.
  const double usable_confidence = nav_.mode == ControlMode::kContinuous
                                       ? std::max(nav_.min_confidence, nav_.track_confidence)
                                       : nav_.min_confidence;
  if (result.valid() && result.shift.confidence >= usable_confidence) {
    unusable_distance_m_ = 0.0;
    low_confidence_ = false;
  } else {
    unusable_distance_m_ += frame_ds_m;
    low_confidence_ = low_confidence_ || unusable_distance_m_ >= nav_.low_confidence_distance_m;
  }
  info.low_confidence = low_confidence_;
  if (result.status == core::DriftStatus::kNoEstimate) {
    info.no_estimate = true;
    // A flat shift vector in continuous mode counts as a lost lock, like a low confidence.
    if (nav_.mode == ControlMode::kContinuous) {
      countLostLock();
    }
  }
  if (!result.valid()) {
    info.state = state_;
    return info;
  }
  if (state_ == ReplayState::kFilling) {
    state_ = ReplayState::kTracking;
  }
  info.estimate = true;
  info.teach_index = result.teach_index;
  info.shift_columns = result.shift.shift_columns;
  info.confidence = result.shift.confidence;
  info.delta_theta_deg = result.drift.delta_theta_deg;
  info.delta_y_m = result.drift.delta_y_m;
  if (ground_ready && result.teach_index < route_->vectorCount()) {
    route_->groundVector(result.teach_index, ground_teach_);
    const core::GroundLateral ground = ground_estimator_.estimate(ground_teach_, ground_.vector());
    info.ground_valid = ground.valid;
    info.ground_lateral_m = ground.lateral_m;
    info.ground_confidence = ground.confidence;
  }

  switch (nav_.mode) {
    case ControlMode::kOpenLoop:
      break;
    case ControlMode::kPaper:
      if (result.shift.confidence >= nav_.min_confidence &&
          std::abs(result.shift.shift_columns) >= nav_.maneuver_min_shift_columns) {
        startManeuver(pose, result.drift.delta_theta_deg, result.drift.delta_y_m);
        info.maneuver_started = true;
      }
      break;
    case ControlMode::kContinuous: {
      const bool shift_ok = result.shift.confidence >= usable_confidence;
      double mean = 0.0;
      for (int i = 0; i < window_count_; ++i) {
        mean += window_offset_rad_[static_cast<std::size_t>(i)];
      }
      mean /= std::max(window_count_, 1);
      const double reference = stabilizing ? anchor_offset_rad_ : mean;
      const double shift_target = reference - result.drift.delta_theta_deg * kRadPerDeg -
                                  nav_.lateral_heading_gain_rad_per_m * result.drift.delta_y_m;
      if (!shift_ok) {
        countLostLock();
        break;
      }
      low_confidence_run_ = 0;
      // The floor is read in a reference heading's frame. It never steers alone — a turned
      // grid can match the teach's at a wrong offset with some confidence — only together with
      // a confident shift whose target lies within ground_gate of that reference (not during
      // a big heading correction, when the rotated floor no longer matches the teach's).
      const bool ground_ok =
          info.ground_valid && info.ground_confidence >= nav_.ground_confidence &&
          std::abs(shift_target - ground_reference_rad_) <= nav_.ground_gate_deg * kRadPerDeg;
      double target = shift_target;
      if (ground_ok) {
        // The heading that points the reference heading's look-ahead floor point, which sits
        // L to the side, back onto the taught path: L = y + X_g·ψ_ref, so aiming at it makes
        // y decay over X_g whatever the heading error was.
        const double ground_target =
            ground_reference_rad_ -
            std::atan2(info.ground_lateral_m, ground_.effectiveDistance_m());
        target = (1.0 - nav_.ground_weight) * shift_target + nav_.ground_weight * ground_target;
      }
      heading_offset_rad_ += nav_.estimate_blend * (target - heading_offset_rad_);
      // A taught route is never replayed further off its heading than this: a runaway of
      // wrong estimates (a garbage argmax after a lost lock) cannot turn the robot around.
      heading_offset_rad_ = clampAbs(heading_offset_rad_, nav_.max_heading_offset_deg * kRadPerDeg);
      // A clipped Δθ (|s| beyond the law's range, typically lateral parallax close to walls)
      // says nothing reliable about the heading: it does not judge the blind start. The floor,
      // when it is used, observes the lateral drift itself.
      if (!lateral_locked_ && !groundSteers() &&
          std::abs(result.drift.delta_theta_deg) < divs_.heading_limit_deg) {
        // The drift of the blind start, judged with the first confident heading target.
        lateral_m_ = lateral_sum_m_rad_ - target * lateral_distance_m_;
        lateral_locked_ = true;
      }
      break;
    }
  }
  info.state = state_;
  return info;
}

double ReplayController::profileTimeAt_s(std::int64_t timestamp_ns) const {
  // The profile clock runs at the rate the last command set, from the last command on.
  if (!have_last_command_) {
    return profile_time_s_;
  }
  return profile_time_s_ +
         profile_time_rate_ *
             std::max(0.0, static_cast<double>(timestamp_ns - last_command_ns_) / kNsPerS);
}

void ReplayController::countLostLock() {
  if (++low_confidence_run_ >= nav_.reacquire_estimates) {
    low_confidence_run_ = 0;
    ++reacquire_count_;
    timeZero();  // the lock is lost: refill and select from the argmax again
  }
}

void ReplayController::startManeuver(const Pose2& now, double delta_theta_deg, double delta_y_m) {
  maneuver_goal_ =
      compose(now, Pose2{nav_.maneuver_length_m, -delta_y_m, -delta_theta_deg * kRadPerDeg});
  maneuver_phase_ = ManeuverPhase::kDrive;
  ++maneuver_count_;
  state_ = ReplayState::kManeuver;
}

VelocityCommand ReplayController::maneuverCommand(const Pose2& now, double speed_mps) {
  VelocityCommand out;
  if (maneuver_phase_ == ManeuverPhase::kDrive) {
    const Pose2 goal = relative(now, maneuver_goal_);  // goal in the robot's frame
    const double reach = std::hypot(goal.x_m, goal.y_m);
    // Progress along the goal heading: ≥ 0 once the robot has passed the goal's line.
    const Pose2 robot_in_goal = relative(maneuver_goal_, now);
    if (reach < kManeuverReach_m || robot_in_goal.x_m >= 0.0) {
      maneuver_phase_ = ManeuverPhase::kTurn;
    } else {
      const double bearing = std::atan2(goal.y_m, goal.x_m);
      const double c = std::max(0.0, std::cos(bearing));
      out.linear_mps = speed_mps * c * c;
      out.angular_radps = clampAbs(kManeuverBearingGain * bearing, nav_.max_turn_rate_radps);
      return out;
    }
  }
  const double error = wrapAngle(maneuver_goal_.theta_rad - now.theta_rad);
  if (std::abs(error) <= nav_.maneuver_heading_tolerance_deg * kRadPerDeg) {
    timeZero();  // the goal pose is reached: a new time zero, then drive blind
    return out;
  }
  double turn = clampAbs(kManeuverTurnGain * error, nav_.max_turn_rate_radps);
  if (std::abs(turn) < kManeuverMinTurn_radps) {
    turn = std::copysign(kManeuverMinTurn_radps, error);
  }
  out.angular_radps = turn;
  return out;
}

VelocityCommand ReplayController::command(const OdometrySample& odometry) {
  if (state_ == ReplayState::kIdle || state_ == ReplayState::kFinished) {
    last_command_turn_radps_ = 0.0;
    profile_time_rate_ = 0.0;
    return {};
  }
  profile_time_s_ = profileTimeAt_s(odometry.timestamp_ns);
  last_command_ns_ = odometry.timestamp_ns;
  have_last_command_ = true;
  const ProfileCommand profile = profileCommand(odometry);
  // Progress along the taught profile per second of taught time: the forward speed commanded
  // over the speed the profile asks for here.
  profile_time_rate_ = profile.speed_mps > 0.0
                           ? std::clamp(profile.out.linear_mps / profile.speed_mps, 0.0, 1.0)
                           : 0.0;
  return profile.out;
}

ReplayController::ProfileCommand ReplayController::profileCommand(const OdometrySample& odometry) {
  ProfileCommand result;
  VelocityCommand& out = result.out;
  const double distance_m = odometry.distance_m - origin_.distance_m;
  if (distance_m >= route_->length_m()) {
    state_ = ReplayState::kFinished;
    last_command_turn_radps_ = 0.0;
    return result;
  }
  const ProfileCursor::Sample taught = command_cursor_.at(distance_m);
  // Never stand still before the end: a profile recorded from rest starts at a crawl.
  const double speed_mps = std::max(taught.command.linear_mps, 0.05);
  result.speed_mps = speed_mps;
  const Pose2 pose = relative(origin_.pose, odometry.pose);

  if (state_ == ReplayState::kManeuver) {
    out = maneuverCommand(pose, speed_mps);
    last_command_turn_radps_ = 0.0;  // the manoeuvre discards frames by itself
    if (state_ != ReplayState::kManeuver) {
      out.linear_mps = speed_mps;
      out.angular_radps = taught.command.angular_radps;
    }
    return result;
  }
  out.linear_mps = speed_mps;
  out.angular_radps = taught.command.angular_radps;
  if (nav_.mode == ControlMode::kContinuous) {
    const double offset = wrapAngle(pose.theta_rad - taught.pose.theta_rad);
    const double ds = std::max(0.0, distance_m - last_distance_m_);
    last_distance_m_ = distance_m;
    lateral_sum_m_rad_ += ds * offset;
    lateral_distance_m_ += ds;
    if (lateral_locked_) {
      lateral_m_ += ds * std::sin(offset - heading_offset_rad_);
    }
    double target = heading_offset_rad_;
    if (nav_.lateral_lookahead_m > 0.0 && !groundSteers()) {
      target -=
          clampAbs(std::atan2(lateralEstimate_m(), nav_.lateral_lookahead_m), kMaxLateralBias_rad);
    }
    const double correction =
        clampAbs(nav_.heading_gain_per_s * (target - offset), nav_.correction_turn_rate_radps);
    out.angular_radps += correction;
    last_command_turn_radps_ = correction;
  } else {
    last_command_turn_radps_ = 0.0;
  }
  out.angular_radps = clampAbs(out.angular_radps, nav_.max_turn_rate_radps);
  return result;
}

}  // namespace divsnav::nav
