#include "divsnav/nav/driving_stage.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>

#include "divsnav/core/shift_selector.h"
#include "divsnav/core/units.h"

namespace divsnav::nav {

namespace {

using core::kRadPerDeg;
// Manoeuvre: heading gain of the drive towards the goal point, 1/s.
constexpr double kManeuverBearingGain = 3.0;
// Manoeuvre: the drive phase ends this close to the goal point, metres.
constexpr double kManeuverReach_m = 0.02;
// Manoeuvre: gain of the final in-place turn, 1/s, and its smallest turn rate, rad/s.
constexpr double kManeuverTurnGain = 2.0;
constexpr double kManeuverMinTurn_radps = 0.03;
// Continuous mode: largest heading bias the lateral correction may add, radians (10°).
constexpr double kMaxLateralBias_rad = 10.0 * kRadPerDeg;
// Never stand still before the end: a profile recorded from rest starts at a crawl, m/s.
constexpr double kMinProfileSpeed_mps = 0.05;

double clampAbs(double value, double limit) {
  return std::clamp(value, -limit, limit);
}

}  // namespace

double profileTimeAt_s(const msg::DrivingFeedback& feedback, std::int64_t timestamp_ns) {
  // The profile clock runs at the rate the last command set, from the last command on.
  if (!feedback.profile_clock_running) {
    return feedback.profile_time_s;
  }
  return feedback.profile_time_s +
         feedback.profile_time_rate *
             std::max(0.0, core::nsToS(timestamp_ns - feedback.profile_clock_since_ns));
}

std::optional<std::string> DrivingStage::configure(const core::DivsParams& divs,
                                                   const NavParams& nav) {
  if (auto error = core::validate(divs)) {
    return error;
  }
  if (auto error = validate(nav)) {
    return error;
  }
  core::DriftFilterParams filter;
  filter.shift_lateral_rad_per_m = nav.filter_shift_lateral_rad_per_m;
  // Successive estimates are not independent readings: each change image averages the last w
  // differences, so it shares w − 1 of its frames with the one before, and its error (a moving
  // object, a floor whose tiles repeat every half metre) is nearly the one before it. Taken as
  // independent, w readings in a row weighed as w, and a stretch of agreeing wrong ones moved
  // the state by many σ: out of a refill with the floor hidden (moving objects, seed 3, entrance
  // +0.25 m: 0.78 m off), or onto the floor's alias half a tile away (bright, seed 4). With w
  // times the variance, w readings in a row weigh as one, which is about what they hold.
  const double overlap = std::sqrt(static_cast<double>(divs.window_frames));
  filter.shift_std_rad = nav.filter_shift_std_deg * kRadPerDeg * overlap;
  filter.ground_std_m = nav.filter_ground_std_m * overlap;
  filter.heading_process_std_rad = nav.filter_heading_process_deg * kRadPerDeg;
  filter.initial_bias_std_rad_per_m = nav.filter_bias_std_deg_per_m * kRadPerDeg;
  filter.bias_process_std_rad_per_m = nav.filter_bias_process_deg_per_m * kRadPerDeg;
  filter.gate_sigma = nav.filter_gate_sigma;
  if (auto error = core::validate(filter)) {
    return error;
  }
  filter_params_ = filter;
  filter_.reset(filter);
  divs_ = divs;
  nav_ = nav;
  filter_steers_ = nav.mode == ControlMode::kContinuous && nav.drift_filter;
  scales_distance_ = divs.correspondence == core::CorrespondenceMode::kVisual &&
                     nav.mode != ControlMode::kOpenLoop;
  stop();
  return std::nullopt;
}

void DrivingStage::start(const Route* route, const msg::Odometry& origin, bool ground_steers,
                         std::optional<double> start_heading_rad) {
  route_ = route;
  cursor_.reset(route);
  origin_ = origin;
  ground_steers_ = ground_steers;
  state_ = DrivingState::kDriving;
  feedback_ = msg::DrivingFeedback{};
  heading_offset_rad_ = 0.0;
  correction_turn_radps_ = 0.0;
  maneuver_count_ = 0;
  unusable_run_ = 0;
  reacquire_count_ = 0;
  lateral_sum_m_rad_ = 0.0;
  lateral_distance_m_ = 0.0;
  last_distance_m_ = 0.0;
  lateral_locked_ = false;
  lateral_m_ = 0.0;
  filter_.reset(filter_params_);
  filter_offset_rad_ = 0.0;
  filter_distance_m_ = 0.0;
  filter_state_ = msg::DriftFilterState{};
  distance_scale_.reset();
  route_distance_m_ = 0.0;
  // Visual correspondence scales the distance on a route without bends only: through a bend
  // the teach paused in, the matches jump (vectors on either side of the pause) and a lateral
  // offset becomes an along-track one (y · the bend's angle) that is no distance error; fed
  // back into the search window, the scale ran away there (the curved corridor 0.22 m off).
  scales_route_ = scales_distance_;
  for (std::size_t i = 0; scales_route_ && i < route->profileSize(); ++i) {
    scales_route_ = std::abs(route->command(i).angular_radps) <= nav_.pause_turn_rate_radps;
  }
  if (filter_steers_ && start_heading_rad && nav_.filter_start_heading_std_deg > 0.0) {
    // The start check's heading: a reading of ψ before the first metre, so the first floor and
    // shift readings are judged against the heading the robot has, not against ψ ≈ 0.
    (void)filter_.updateHeading(*start_heading_rad, nav_.filter_start_heading_std_deg * kRadPerDeg);
    heading_offset_rad_ = believedTaughtOffset_rad(filter_offset_rad_);
  }
  publishFilter(msg::FilterVerdict::kNone, msg::FilterVerdict::kNone);
  publish(origin.timestamp_ns);
}

void DrivingStage::stop() {
  state_ = DrivingState::kIdle;
  correction_turn_radps_ = 0.0;
  feedback_.profile_time_rate = 0.0;
  publish(feedback_.timestamp_ns);
}

void DrivingStage::publish(std::int64_t now_ns) {
  feedback_.timestamp_ns = now_ns;
  ++feedback_.sequence;
  feedback_.running = state_ == DrivingState::kDriving || state_ == DrivingState::kManeuver;
  feedback_.discard_frames = state_ == DrivingState::kManeuver;
  feedback_.heading_offset_target_rad = heading_offset_rad_;
  feedback_.correction_turn_radps = correction_turn_radps_;
  feedback_.filter = filter_state_;
}

void DrivingStage::publishFilter(msg::FilterVerdict shift, msg::FilterVerdict ground) {
  if (!filter_steers_) {
    return;  // all zero: the filter does not steer
  }
  filter_state_.heading_rad = filter_.heading_rad();
  filter_state_.lateral_m = filter_.lateral_m();
  filter_state_.heading_std_rad = filter_.headingStd_rad();
  filter_state_.lateral_std_m = filter_.lateralStd_m();
  filter_state_.bias_rad_per_m = filter_.bias_rad_per_m();
  filter_state_.bias_std_rad_per_m = filter_.biasStd_rad_per_m();
  filter_state_.shift = shift;
  filter_state_.ground = ground;
}

void DrivingStage::timeZero() {
  ++feedback_.time_zero_epoch;
}

void DrivingStage::countLostLock() {
  if (++unusable_run_ >= nav_.reacquire_estimates) {
    unusable_run_ = 0;
    ++reacquire_count_;
    timeZero();  // the lock is lost: refill and select from the argmax again
  }
}

const msg::DrivingFeedback& DrivingStage::step(const msg::DriftEstimate& estimate,
                                               std::int64_t now_ns) {
  if (!feedback_.running || estimate.use != msg::FrameUse::kPushed) {
    return feedback_;
  }
  if (estimate.status == msg::EstimateStatus::kNoEstimate &&
      nav_.mode == ControlMode::kContinuous) {
    countLostLock();  // a flat shift vector counts as a lost lock, like a low confidence
  }
  if (estimate.status == msg::EstimateStatus::kEstimate) {
    scaleDistance(estimate);
    switch (nav_.mode) {
      case ControlMode::kOpenLoop:
        break;
      case ControlMode::kPaper:
        if (estimate.confidence >= nav_.min_confidence &&
            std::abs(estimate.shift_columns) >= nav_.maneuver_min_shift_columns) {
          startManeuver(estimate.pose, estimate.delta_theta_deg, estimate.delta_y_m);
        }
        break;
      case ControlMode::kContinuous:
        if (filter_steers_) {
          filterEstimate(estimate);
        } else {
          steerToEstimate(estimate);
        }
        break;
    }
  }
  publish(now_ns);
  return feedback_;
}

void DrivingStage::scaleDistance(const msg::DriftEstimate& estimate) {
  const std::span<const double> taught = route_->vectorDistance_m();
  if (!scales_route_ || estimate.teach_index >= taught.size() ||
      estimate.confidence < std::max(nav_.min_confidence, nav_.track_confidence)) {
    return;
  }
  (void)distance_scale_.offer(estimate.distance_m, taught[estimate.teach_index]);
  feedback_.distance_scale = distance_scale_.scale();
}

void DrivingStage::steerToEstimate(const msg::DriftEstimate& estimate) {
  const double usable_confidence = std::max(nav_.min_confidence, nav_.track_confidence);
  const double shift_target = estimate.reference_offset_rad -
                              estimate.delta_theta_deg * kRadPerDeg -
                              nav_.lateral_heading_gain_rad_per_m * estimate.delta_y_m;
  if (estimate.confidence < usable_confidence) {
    countLostLock();
    return;
  }
  unusable_run_ = 0;
  // The floor is read in a reference heading's frame. It never steers alone — a turned grid
  // can match the teach's at a wrong offset with some confidence — only together with a
  // confident shift whose target lies within ground_gate of that reference (not during a big
  // heading correction, when the rotated floor no longer matches the teach's).
  const bool ground_ok =
      estimate.ground_valid && estimate.ground_confidence >= nav_.ground_confidence &&
      std::abs(shift_target - estimate.ground_reference_rad) <= nav_.ground_gate_deg * kRadPerDeg;
  double target = shift_target;
  if (ground_ok) {
    // The heading that points the reference heading's look-ahead floor point, which sits L to
    // the side, back onto the taught path: L = y + X_g·ψ_ref, so aiming at it makes y decay
    // over X_g whatever the heading error was.
    const double ground_target = estimate.ground_reference_rad -
                                 std::atan2(estimate.ground_lateral_m, estimate.ground_lookahead_m);
    target = (1.0 - nav_.ground_weight) * shift_target + nav_.ground_weight * ground_target;
  }
  heading_offset_rad_ += nav_.estimate_blend * (target - heading_offset_rad_);
  // A taught route is never replayed further off its heading than this: a runaway of wrong
  // estimates (a garbage argmax after a lost lock) cannot turn the robot around.
  heading_offset_rad_ = clampAbs(heading_offset_rad_, nav_.max_heading_offset_deg * kRadPerDeg);
  // A clipped Δθ (|s| beyond the law's range, typically lateral parallax close to walls) says
  // nothing reliable about the heading: it does not judge the blind start. The floor, when it
  // is used, observes the lateral drift itself.
  if (!lateral_locked_ && !ground_steers_ &&
      std::abs(estimate.delta_theta_deg) < divs_.heading_limit_deg) {
    // The drift of the blind start, judged with the first confident heading target.
    lateral_m_ = lateral_sum_m_rad_ - target * lateral_distance_m_;
    lateral_locked_ = true;
  }
}

void DrivingStage::filterEstimate(const msg::DriftEstimate& estimate) {
  // Both readings are taken in reference headings (odometry, relative to the taught heading):
  // the filter reads them relative to the current one.
  const auto verdict = [](core::FilterVerdict v) { return static_cast<msg::FilterVerdict>(v); };
  // The readings' frames lie this far back from the filter's last prediction: the heading
  // drift b has turned the robot by b·lever since them.
  const double lever_m = std::max(0.0, filter_distance_m_ - estimate.reference_distance_m);
  msg::FilterVerdict ground = msg::FilterVerdict::kNone;
  msg::FilterVerdict shift = msg::FilterVerdict::kNone;
  filter_state_.ground_mahalanobis2 = 0.0;
  filter_state_.shift_mahalanobis2 = 0.0;
  if (estimate.ground_valid && estimate.ground_confidence >= nav_.ground_confidence &&
      estimate.ground_lookahead_m > 0.0) {
    ground = verdict(filter_.updateGround(estimate.ground_lateral_m, estimate.ground_lookahead_m,
                                          estimate.ground_reference_rad - filter_offset_rad_,
                                          estimate.ground_confidence, lever_m));
    filter_state_.ground_mahalanobis2 = filter_.lastMahalanobis2();
  }
  const double usable_confidence = std::max(nav_.min_confidence, nav_.track_confidence);
  if (estimate.confidence < usable_confidence) {
    countLostLock();
  } else {
    unusable_run_ = 0;
  }
  // The shift is a heading reading only within the law's range: beyond it (a clipped Δθ) it is
  // typically lateral parallax close to walls, which says nothing reliable about the heading.
  // (Measured: also accepting readings beyond it whose reference heading lies as far from the
  // current one, as odometry drifts with unequal wheels, did worse.)
  const double law_deg = estimate.shift_columns * divs_.heading_gain_deg_per_column;
  if (estimate.confidence >= std::max(usable_confidence, nav_.filter_shift_confidence) &&
      std::abs(law_deg) <= divs_.heading_limit_deg) {
    // Read as the angle its columns span, not through the law's gain: g_θ = 1°/column where a
    // column of a 60° camera's 50 spans 1.2°, which made a 5° heading error read as 4° while
    // odometry saw 5°, and the filter took the difference for drift (b).
    const double shift_rad =
        estimate.shift_columns * core::columnAngle_rad(nav_.ground.camera_hfov_deg, divs_.bins);
    shift =
        verdict(filter_.updateShift(shift_rad, estimate.reference_offset_rad - filter_offset_rad_,
                                    estimate.confidence, lever_m));
    filter_state_.shift_mahalanobis2 = filter_.lastMahalanobis2();
  }
  // The believed taught heading in odometry's frame (the floor grid's reference heading).
  heading_offset_rad_ = believedTaughtOffset_rad(filter_offset_rad_);
  publishFilter(shift, ground);
}

double DrivingStage::believedTaughtOffset_rad(double offset_rad) const {
  return clampAbs(offset_rad - filter_.heading_rad(), nav_.max_heading_offset_deg * kRadPerDeg);
}

double DrivingStage::steerFilter(double offset_rad, double ds_m, double odometry_distance_m,
                                 double speed_mps) {
  filter_.predict(ds_m, offset_rad - filter_offset_rad_);
  filter_offset_rad_ = offset_rad;
  filter_distance_m_ = odometry_distance_m;
  publishFilter(filter_state_.shift, filter_state_.ground);
  // Aim at the heading that makes the lateral offset decay over the lookahead, then turn
  // towards it; the target never leaves the taught heading (by odometry) by more than the bound.
  double wanted_rad = 0.0;
  if (nav_.lateral_lookahead_m > 0.0) {
    wanted_rad =
        -clampAbs(std::atan2(filter_.lateral_m(), nav_.lateral_lookahead_m), kMaxLateralBias_rad);
  }
  const double target_offset = clampAbs(offset_rad - filter_.heading_rad() + wanted_rad,
                                        nav_.max_heading_offset_deg * kRadPerDeg);
  heading_offset_rad_ = believedTaughtOffset_rad(offset_rad);
  // The heading drift b turns the robot by b·v unseen: turn that much the other way.
  return clampAbs(
      nav_.heading_gain_per_s * (target_offset - offset_rad) - filter_.bias_rad_per_m() * speed_mps,
      nav_.correction_turn_rate_radps);
}

void DrivingStage::startManeuver(const msg::Pose2& now, double delta_theta_deg, double delta_y_m) {
  maneuver_goal_ =
      compose(now, msg::Pose2{nav_.maneuver_length_m, -delta_y_m, -delta_theta_deg * kRadPerDeg});
  maneuver_phase_ = ManeuverPhase::kDrive;
  ++maneuver_count_;
  state_ = DrivingState::kManeuver;
}

msg::Twist DrivingStage::maneuverCommand(const msg::Pose2& now, double speed_mps) {
  msg::Twist out;
  if (maneuver_phase_ == ManeuverPhase::kDrive) {
    const msg::Pose2 goal = relative(now, maneuver_goal_);  // goal in the robot's frame
    const double reach = std::hypot(goal.x_m, goal.y_m);
    // Progress along the goal heading: ≥ 0 once the robot has passed the goal's line.
    const msg::Pose2 robot_in_goal = relative(maneuver_goal_, now);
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
    state_ = DrivingState::kDriving;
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

msg::VelocityCommand DrivingStage::step(const msg::Odometry& odometry, std::int64_t now_ns) {
  msg::VelocityCommand command;
  command.timestamp_ns = now_ns;
  command.source = msg::CommandSource::kSafety;
  if (state_ == DrivingState::kIdle || state_ == DrivingState::kFinished) {
    correction_turn_radps_ = 0.0;
    feedback_.profile_time_rate = 0.0;
    publish(now_ns);
    return command;
  }
  feedback_.profile_time_s = profileTimeAt_s(feedback_, odometry.timestamp_ns);
  feedback_.profile_clock_since_ns = odometry.timestamp_ns;
  feedback_.profile_clock_running = true;
  const ProfileCommand profile = profileCommand(odometry);
  // Progress along the taught profile per second of taught time: the forward speed commanded
  // over the speed the profile asks for here.
  feedback_.profile_time_rate =
      profile.speed_mps > 0.0 ? std::clamp(profile.out.linear_mps / profile.speed_mps, 0.0, 1.0)
                              : 0.0;
  command.twist = profile.out;
  if (state_ != DrivingState::kFinished) {
    command.source = msg::CommandSource::kReplay;
  }
  publish(now_ns);
  return command;
}

double DrivingStage::steer(double offset_rad, double ds_m) {
  lateral_sum_m_rad_ += ds_m * offset_rad;
  lateral_distance_m_ += ds_m;
  if (lateral_locked_) {
    lateral_m_ += ds_m * std::sin(offset_rad - heading_offset_rad_);
  }
  double target = heading_offset_rad_;
  if (nav_.lateral_lookahead_m > 0.0 && !ground_steers_) {
    target -= clampAbs(std::atan2(lateral_m_, nav_.lateral_lookahead_m), kMaxLateralBias_rad);
  }
  return clampAbs(nav_.heading_gain_per_s * (target - offset_rad), nav_.correction_turn_rate_radps);
}

DrivingStage::ProfileCommand DrivingStage::profileCommand(const msg::Odometry& odometry) {
  ProfileCommand result;
  msg::Twist& out = result.out;
  double distance_m = odometry.distance_m - origin_.distance_m;
  if (scales_route_) {
    // Along the route: odometry's distance scaled by visual correspondence, never backwards.
    route_distance_m_ = std::max(route_distance_m_, distance_m * feedback_.distance_scale);
    distance_m = route_distance_m_;
  }
  if (distance_m >= route_->length_m()) {
    state_ = DrivingState::kFinished;
    correction_turn_radps_ = 0.0;
    return result;
  }
  const ProfileCursor::Sample taught = cursor_.at(distance_m);
  const double speed_mps = std::max(taught.command.linear_mps, kMinProfileSpeed_mps);
  result.speed_mps = speed_mps;
  const msg::Pose2 pose = relative(origin_.pose, odometry.pose);

  if (state_ == DrivingState::kManeuver) {
    out = maneuverCommand(pose, speed_mps);
    correction_turn_radps_ = 0.0;  // the manoeuvre discards frames by itself
    if (state_ != DrivingState::kManeuver) {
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
    if (filter_steers_) {
      // b is learnt on straights (in a bend an along-track error reads as drift); carried
      // through bends.
      filter_.setBiasLearning(std::abs(taught.command.angular_radps) <=
                              nav_.filter_bias_turn_rate_radps);
      correction_turn_radps_ =
          steerFilter(offset, ds, odometry.distance_m - origin_.distance_m, speed_mps);
    } else {
      correction_turn_radps_ = steer(offset, ds);
    }
    out.angular_radps += correction_turn_radps_;
  } else {
    correction_turn_radps_ = 0.0;
  }
  out.angular_radps = clampAbs(out.angular_radps, nav_.max_turn_rate_radps);
  return result;
}

}  // namespace divsnav::nav
