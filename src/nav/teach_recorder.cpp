#include "divsnav/nav/teach_recorder.h"

#include <cmath>

#include "divsnav/core/units.h"

namespace divsnav::nav {

std::optional<std::string> TeachRecorder::configure(const core::DivsParams& divs,
                                                    const NavParams& nav, int width, int height,
                                                    std::size_t max_frames) {
  if (auto error = core::validate(divs)) {
    return error;
  }
  if (auto error = validate(nav)) {
    return error;
  }
  if (max_frames == 0) {
    return std::string("a route needs room for at least one frame");
  }
  if (auto error = stream_.configure(divs, width, height)) {
    return error;
  }
  if (auto error = ground_.configure(nav.ground, divs, width, height)) {
    return error;
  }
  divs_ = divs;
  nav_ = nav;
  max_frames_ = max_frames;
  route_params_ = RouteParams{divs, nav.ground, width, height};
  refused_frames_ = 0;
  selector_ = core::FrameSelector(divs.selection_distance_m);
  route_.reserve(max_frames, divs.bins, nav.ground.bins);
  configured_ = true;
  recording_ = false;
  return std::nullopt;
}

void TeachRecorder::start(const msg::Odometry& origin) {
  if (!configured_) {
    return;
  }
  route_.clear();
  route_.setParams(route_params_);
  stream_.reset();
  ground_.reset();
  selector_.reset();
  origin_ = origin;
  have_last_selected_ = false;
  recording_ = true;
}

TeachFrameResult TeachRecorder::step(const FrameInput& frame, std::int64_t now_ns) {
  (void)now_ns;
  return offer(frame.image, frame.odometry, operator_command_.twist);
}

TeachFrameResult TeachRecorder::offer(const core::ImageView& frame, const msg::Odometry& odometry,
                                      const msg::Twist& command) {
  if (!recording_) {
    return TeachFrameResult::kNotStarted;
  }
  if (!stream_.accepts(frame)) {
    ++refused_frames_;
    return TeachFrameResult::kRefused;
  }
  if (odometry.timestamp_ns < origin_.timestamp_ns) {
    // Captured before the teach began (a frame still in flight when the start came): it is not
    // part of the route, and its time since the start would be negative.
    return TeachFrameResult::kSkipped;
  }
  const double distance_m = odometry.distance_m - origin_.distance_m;
  if (!selector_.offer(distance_m)) {
    return TeachFrameResult::kSkipped;
  }
  if (route_.profileSize() >= route_.capacity()) {
    return TeachFrameResult::kRouteFull;
  }
  const double time_s = core::nsToS(odometry.timestamp_ns - origin_.timestamp_ns);
  const msg::Pose2 pose = relative(origin_.pose, odometry.pose);

  // Turn rate actually driven since the last selected frame, as the encoders saw it.
  double measured_turn_radps = 0.0;
  if (have_last_selected_) {
    const double dt_s = core::nsToS(odometry.timestamp_ns - last_selected_.timestamp_ns);
    if (dt_s > 0.0) {
      measured_turn_radps =
          wrapAngle(odometry.pose.theta_rad - last_selected_.pose.theta_rad) / dt_s;
    }
  }
  last_selected_ = odometry;
  have_last_selected_ = true;

  (void)route_.appendProfile(time_s, distance_m, pose, command);
  const bool turning = std::abs(command.angular_radps) > nav_.pause_turn_rate_radps ||
                       std::abs(measured_turn_radps) > nav_.pause_turn_rate_radps;
  if (turning) {
    stream_.reset();  // no change vector may mix the turn in; a time zero after it
    ground_.reset();
    return TeachFrameResult::kProfile;
  }
  // The teach defines the floor grid's reference heading: the camera's own (yaw 0).
  const bool ground_ready = ground_.push(frame, 0.0);
  if (!stream_.push(frame)) {
    return TeachFrameResult::kProfile;
  }
  const std::span<const core::ChangeValue> ground_vector =
      ground_ready ? ground_.vector() : std::span<const core::ChangeValue>{};
  if (!route_.appendVector(time_s, distance_m, stream_.changeVector(), ground_vector)) {
    return TeachFrameResult::kProfile;
  }
  return TeachFrameResult::kVector;
}

Route TeachRecorder::takeRoute() {
  recording_ = false;
  Route out = std::move(route_);
  route_ = Route();
  if (configured_) {
    route_.reserve(max_frames_, divs_.bins, nav_.ground.bins);
  }
  return out;
}

}  // namespace divsnav::nav
