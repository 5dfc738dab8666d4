#include "divsnav/nav/estimation_stage.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "divsnav/core/floor_to_int.h"
#include "divsnav/core/units.h"

namespace divsnav::nav {

namespace {

using core::kRadPerDeg;
// A replay frame this many selected frames from the teach vectors on either side of a stretch
// the teach recorded none for still belongs to them (inTeachGap()).
constexpr double kTeachGapMarginFrames = 5.0;

msg::EstimateStatus toStatus(core::DriftStatus status) {
  switch (status) {
    case core::DriftStatus::kNoEstimate:
      return msg::EstimateStatus::kNoEstimate;
    case core::DriftStatus::kEstimate:
      return msg::EstimateStatus::kEstimate;
    case core::DriftStatus::kRefused:
    case core::DriftStatus::kFilling:
      break;
  }
  return msg::EstimateStatus::kFilling;
}

}  // namespace

void fillEstimate(const core::DriftResult& result, msg::DriftEstimate& out) {
  out.status = toStatus(result.status);
  if (!result.valid()) {
    return;
  }
  out.teach_index = result.teach_index;
  out.shift_columns = result.shift.shift_columns;
  out.confidence = result.shift.confidence;
  out.delta_theta_deg = result.drift.delta_theta_deg;
  out.delta_y_m = result.drift.delta_y_m;
}

double expectedGroundLateral_m(const msg::DrivingFeedback& feedback, double reference_rad,
                               double lookahead_m) {
  // The filter's floor model z = y + X_g·(ψ + a), a = reference − the odometry offset of its
  // last prediction, whose ψ that offset minus the believed taught heading (the target) is.
  return feedback.filter.lateral_m +
         lookahead_m * (reference_rad - feedback.heading_offset_target_rad);
}

std::optional<std::string> EstimationStage::configure(const core::DivsParams& divs,
                                                      const NavParams& nav, int width, int height) {
  configured_ = false;
  state_ = EstimationState::kIdle;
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
  stabilizing_ = nav.mode == ControlMode::kContinuous && nav.stabilize;
  centres_ground_ = nav.mode == ControlMode::kContinuous && nav.drift_filter;
  width_ = width;
  height_ = height;
  selector_ = core::FrameSelector(divs.selection_distance_m);
  window_offset_rad_.assign(static_cast<std::size_t>(divs.window_frames) + 1, 0.0);
  window_distance_m_.assign(window_offset_rad_.size(), 0.0);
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
  column_tangent_.resize(static_cast<std::size_t>(width));
  for (int u = 0; u < width; ++u) {
    column_tangent_[static_cast<std::size_t>(u)] = (u + 0.5 - 0.5 * width) / focal_px_;
  }
  remap_.configure(width, height);
  configured_ = true;
  return std::nullopt;
}

bool EstimationStage::start(const Route* route, const msg::Odometry& origin) {
  state_ = EstimationState::kIdle;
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
  cursor_.reset(route);
  gap_cursor_ = 0;
  route_distance_m_ = 0.0;
  origin_ = origin;
  feedback_ = msg::DrivingFeedback{};
  feedback_.running = true;
  applied_epoch_ = 0;
  ground_active_ = nav_.mode == ControlMode::kContinuous && nav_.ground_weight > 0.0 &&
                   ground_.enabled() && route->groundBins() == ground_.bins();
  selection_index_ = 0;
  last_frame_distance_m_ = 0.0;
  unusable_distance_m_ = 0.0;
  low_confidence_ = false;
  estimator_.restart();  // a time zero, and correspondence from the route's start
  restartStream();
  return true;
}

void EstimationStage::stop() {
  state_ = EstimationState::kIdle;
  route_ = nullptr;
}

void EstimationStage::step(const msg::DrivingFeedback& feedback) {
  feedback_ = feedback;
}

void EstimationStage::timeZero() {
  estimator_.timeZero();
  restartStream();
}

void EstimationStage::restartStream() {
  ground_pending_ = true;
  selector_.reset();
  window_head_ = 0;
  window_count_ = 0;
  anchor_pending_ = true;
  state_ = EstimationState::kFilling;
}

bool EstimationStage::turning(double taught_turn_radps) const {
  // Stabilised frames do not see the correction turns; raw ones do.
  return std::abs(taught_turn_radps) > nav_.pause_turn_rate_radps ||
         (!stabilizing_ && std::abs(feedback_.correction_turn_radps) > nav_.pause_turn_rate_radps);
}

bool EstimationStage::inTeachGap(double distance_m) {
  const std::span<const double> taught = route_->vectorDistance_m();
  const std::size_t n = taught.size();
  if (gap_cursor_ >= n || taught[gap_cursor_] > distance_m) {
    gap_cursor_ = 0;  // behind the cursor (never in a forward replay): from the start
  }
  while (gap_cursor_ + 1 < n && taught[gap_cursor_ + 1] <= distance_m) {
    ++gap_cursor_;
  }
  if (gap_cursor_ + 1 >= n || taught[gap_cursor_] >= distance_m) {
    return false;  // before the first vector (the teach's own filling) or past the last
  }
  // Consecutive vectors lie one selected frame apart; a restarted teach stream needs w frames
  // before its next vector. Half of that tells the two apart.
  const double q = divs_.selection_distance_m;
  const double gap_m = taught[gap_cursor_ + 1] - taught[gap_cursor_];
  if (gap_m <= std::max(0.5 * divs_.window_frames, 3.0) * q) {
    return false;
  }
  // Within a few selected frames of the vectors on either side it is still their stretch.
  const double margin_m = kTeachGapMarginFrames * q;
  return distance_m > taught[gap_cursor_] + margin_m &&
         distance_m < taught[gap_cursor_ + 1] - margin_m;
}

const core::ColumnRemap& EstimationStage::stabilize(double delta_rad) {
  // Column u sees the ray at angle a_u = atan(x_u), x_u = (u + ½ − c) / f; turned by δ it is
  // seen at column c + f·tan(a_u + δ) = c + f·(x_u + tan δ) / (1 − x_u·tan δ): one tan a frame
  // instead of an atan and a tan per column. Rays turned to or past ±90° are seen by no column.
  //
  // Without a branch, so that it vectorises: every column is computed, the ones no ray reaches
  // are told by −1. The source is clamped into [−1, width] before it becomes an integer (an
  // out-of-range conversion is undefined), which changes none of the columns inside, and
  // floored by core::floorToInt().
  const double c = 0.5 * width_;
  const bool turnable = std::abs(delta_rad) < 0.5 * std::numbers::pi - 1e-3;
  const double t = turnable ? std::tan(delta_rad) : 0.0;
  const double f = focal_px_;
  const double width = width_;
  const double* __restrict tangent = column_tangent_.data();
  int* __restrict out = source_column_.data();
  for (int u = 0; u < width_; ++u) {
    const double x = tangent[u];
    const double denominator = 1.0 - x * t;
    const bool seen = turnable & (denominator > 1e-3);
    const double at = c + f * (x + t) / (seen ? denominator : 1.0);
    const double clamped = seen ? std::min(std::max(at, -1.0), width) : -1.0;
    const int source = core::floorToInt(clamped);
    out[u] = source >= 0 && source < width_ ? source : -1;
  }
  (void)remap_.setMap(source_column_);  // sized at configure(): never refused
  return remap_;
}

double EstimationStage::pushDistance(double distance_m) {
  // Called before pushOffset() moves the ring's head: the same slot and count.
  window_distance_m_[static_cast<std::size_t>(window_head_)] = distance_m;
  const int count = std::min(window_count_ + 1, static_cast<int>(window_distance_m_.size()));
  double mean = 0.0;
  for (int i = 0; i < count; ++i) {
    mean += window_distance_m_[static_cast<std::size_t>(i)];
  }
  return mean / count;
}

double EstimationStage::pushOffset(double offset_rad) {
  const int ring = static_cast<int>(window_offset_rad_.size());
  window_offset_rad_[static_cast<std::size_t>(window_head_)] = offset_rad;
  window_head_ = (window_head_ + 1) % ring;
  window_count_ = std::min(window_count_ + 1, ring);
  if (stabilizing_) {
    return anchor_offset_rad_;
  }
  double mean = 0.0;
  for (int i = 0; i < window_count_; ++i) {
    mean += window_offset_rad_[static_cast<std::size_t>(i)];
  }
  return mean / std::max(window_count_, 1);
}

bool EstimationStage::pushGround(const core::ImageView& frame, double offset_rad) {
  if (!ground_active_) {
    return false;
  }
  // The floor grid is sampled from the raw frame, yawed exactly (by odometry) to a reference
  // heading that stays fixed while the ground stream fills — a moving one would make successive
  // grids differ by a rotation, all change. The reference is the heading the driving stage
  // takes for the taught one; when that belief moves by more than ground_rebase, the ground
  // stream starts again from the new belief, so L = y + X_g·ψ carries only its residual error.
  const double target_rad = feedback_.heading_offset_target_rad;
  if (ground_pending_ ||
      std::abs(target_rad - ground_reference_rad_) > nav_.ground_rebase_deg * kRadPerDeg) {
    ground_.reset();
    ground_reference_rad_ = target_rad;
    ground_pending_ = false;
  }
  return ground_.push(frame, wrapAngle(offset_rad - ground_reference_rad_));
}

void EstimationStage::judgeConfidence(const core::DriftResult& result, double ds_m) {
  // Usable: an estimate confident enough for this mode to act on.
  const double usable_confidence = nav_.mode == ControlMode::kContinuous
                                       ? std::max(nav_.min_confidence, nav_.track_confidence)
                                       : nav_.min_confidence;
  if (result.valid() && result.shift.confidence >= usable_confidence) {
    unusable_distance_m_ = 0.0;
    low_confidence_ = false;
  } else {
    unusable_distance_m_ += ds_m;
    low_confidence_ = low_confidence_ || unusable_distance_m_ >= nav_.low_confidence_distance_m;
  }
}

double EstimationStage::groundSearchCentre_m() const {
  return centres_ground_ ? expectedGroundLateral_m(feedback_, ground_reference_rad_,
                                                   ground_.effectiveDistance_m())
                         : 0.0;
}

void EstimationStage::compareGround(std::size_t teach_index, msg::DriftEstimate& out) {
  if (teach_index >= route_->vectorCount()) {
    return;
  }
  route_->groundVector(teach_index, ground_teach_);
  const core::GroundLateral ground =
      ground_estimator_.estimate(ground_teach_, ground_.vector(), groundSearchCentre_m());
  out.ground_valid = ground.valid;
  out.ground_lateral_m = ground.lateral_m;
  out.ground_confidence = ground.confidence;
}

msg::DriftEstimate EstimationStage::step(const FrameInput& frame, std::int64_t now_ns) {
  (void)now_ns;
  msg::DriftEstimate out;
  out.timestamp_ns = frame.meta.timestamp_ns;
  out.filter = feedback_.filter;  // the drift filter after the estimate before this one
  ProfileCursor::Sample taught;
  double ds_m = 0.0;
  if (admit(frame, out, taught, ds_m)) {
    push(frame, taught, ds_m, out);
  }
  return out;
}

bool EstimationStage::admit(const FrameInput& frame, msg::DriftEstimate& out,
                            ProfileCursor::Sample& taught, double& ds_m) {
  if (state_ == EstimationState::kIdle || !feedback_.running) {
    out.low_confidence = low_confidence_;
    return false;  // FrameUse::kNotRunning
  }
  if (feedback_.time_zero_epoch != applied_epoch_) {
    applied_epoch_ = feedback_.time_zero_epoch;
    timeZero();  // the driving stage asked for a new time zero (manoeuvre over, lock lost)
  }
  out.time_zero_epoch = applied_epoch_;
  out.low_confidence = low_confidence_;
  const core::ImageView& image = frame.image;
  if (!image.valid() || image.width != width_ || image.height != height_) {
    ++refused_frames_;  // never selected, never estimated from: as if it had not come
    out.use = msg::FrameUse::kRefused;
    return false;
  }
  if (frame.odometry.timestamp_ns < origin_.timestamp_ns) {
    out.use = msg::FrameUse::kSkipped;  // captured before the replay began: not part of it
    return false;
  }
  const double distance_m = frame.odometry.distance_m - origin_.distance_m;
  out.distance_m = distance_m;
  out.pose = relative(origin_.pose, frame.odometry.pose);
  out.selection_index = selection_index_;
  if (!selector_.offer(distance_m)) {
    out.use = msg::FrameUse::kSkipped;
    return false;
  }
  ++selection_index_;
  ds_m = std::max(0.0, distance_m - last_frame_distance_m_);
  last_frame_distance_m_ = distance_m;
  if (feedback_.discard_frames) {
    out.use = msg::FrameUse::kDiscardedManeuver;  // frames taken while manoeuvring (Fig. 6)
    return false;
  }
  // Along the route, as the driving stage maps the odometry distance (never backwards).
  route_distance_m_ = std::max(route_distance_m_, routeDistance_m(feedback_, distance_m));
  taught = cursor_.at(route_distance_m_);
  if (turning(taught.command.angular_radps)) {
    state_ = EstimationState::kPaused;
    out.use = msg::FrameUse::kDiscardedTurn;
    return false;
  }
  if (state_ == EstimationState::kPaused) {
    timeZero();  // the turn is over: a new time zero, then this frame starts the refill
  }
  return true;
}

void EstimationStage::push(const FrameInput& frame, const ProfileCursor::Sample& taught,
                           double ds_m, msg::DriftEstimate& out) {
  const double offset_rad = wrapAngle(out.pose.theta_rad - taught.pose.theta_rad);
  if (anchor_pending_) {
    anchor_offset_rad_ = offset_rad;
    anchor_pending_ = false;
  }
  out.reference_distance_m = pushDistance(out.distance_m);
  out.reference_offset_rad = pushOffset(offset_rad);

  // The two independent pieces of the step: the camera image's (stabilisation, DiVS update,
  // drift estimate) and the floor's (grid, floor stream). They share no state; the runner may
  // run them at the same time.
  struct ImagePiece {
    EstimationStage* stage = nullptr;
    const core::ImageView* image = nullptr;
    double delta_rad = 0.0;
    core::StepPosition position;
    core::DriftResult result;
  } image_piece{this, &frame.image, wrapAngle(offset_rad - anchor_offset_rad_), {}, {}};
  image_piece.position.index = out.selection_index;
  image_piece.position.time_s = profileTimeAt_s(feedback_, frame.odometry.timestamp_ns);
  image_piece.position.distance_m = route_distance_m_;
  struct GroundPiece {
    EstimationStage* stage;
    const core::ImageView* image;
    double offset_rad;
    bool ready;
  } ground_piece{this, &frame.image, offset_rad, false};
  const ParallelRunner::Task image_task = [](void* context) {
    auto& p = *static_cast<ImagePiece*>(context);
    EstimationStage& s = *p.stage;
    // Stabilised: the stream takes the frame through the column map row by row.
    p.result = s.stabilizing_ ? s.estimator_.step(*p.image, s.stabilize(p.delta_rad), p.position,
                                                  s.route_->teachRoute())
                              : s.estimator_.step(*p.image, p.position, s.route_->teachRoute());
  };
  const ParallelRunner::Task ground_task = [](void* context) {
    auto& p = *static_cast<GroundPiece*>(context);
    p.ready = p.stage->pushGround(*p.image, p.offset_rad);
  };
  if (runner_ != nullptr && ground_active_) {
    runner_->runBoth(image_task, &image_piece, ground_task, &ground_piece);
  } else {
    image_task(&image_piece);
    ground_task(&ground_piece);
  }
  const bool ground_ready = ground_piece.ready;
  const core::DriftResult& result = image_piece.result;
  out.use = msg::FrameUse::kPushed;
  if (result.status != core::DriftStatus::kRefused && inTeachGap(route_distance_m_)) {
    // The teach paused here (a turn by its command or its encoders, where the replay's taught
    // turn rate may stay below the threshold) and refilled its stream: its nearest vector is
    // from another stretch, and a shift against it says nothing. No estimate, as if this
    // stream were filling; the frame still fills it, as the teach's frames after its pause
    // filled the vector that ends it.
    out.status = msg::EstimateStatus::kFilling;
    return;
  }
  fillEstimate(result, out);
  judgeConfidence(result, ds_m);
  out.low_confidence = low_confidence_;
  if (!result.valid()) {
    return;
  }
  if (state_ == EstimationState::kFilling) {
    state_ = EstimationState::kTracking;
  }
  out.ground_reference_rad = ground_reference_rad_;
  out.ground_lookahead_m = ground_.effectiveDistance_m();
  if (ground_ready) {
    compareGround(result.teach_index, out);
  }
}

}  // namespace divsnav::nav
