#include "divsnav/nav/route.h"

#include <algorithm>

#include "divsnav/core/change_vector_codec.h"

namespace divsnav::nav {

const char* incompatibility(const RouteParams& taught, const RouteParams& replay) {
  if (taught.width != replay.width || taught.height != replay.height) {
    return "the camera frame size differs from the route's";
  }
  const core::DivsParams& t = taught.divs;
  const core::DivsParams& r = replay.divs;
  if (t.window_frames != r.window_frames) {
    return "w (binary images per change image) differs from the route's";
  }
  if (t.bins != r.bins) {
    return "d (change-vector bins) differs from the route's";
  }
  if (t.selection_distance_m != r.selection_distance_m) {
    return "q (distance between selected frames) differs from the route's";
  }
  if (t.downscale != r.downscale) {
    return "the image downscale differs from the route's";
  }
  if (t.otsu_region != r.otsu_region) {
    return "the Otsu region differs from the route's";
  }
  if (taught.ground.downscale != replay.ground.downscale) {
    return "ground_downscale (the scale the floor grid samples the frame at) differs from the "
           "route's: set the route's value, or teach the route again";
  }
  // The floor geometry: every parameter but the comparison's search range.
  core::GroundParams replay_ground = replay.ground;
  replay_ground.max_offset_m = taught.ground.max_offset_m;
  if (!(replay_ground == taught.ground)) {
    return "the floor geometry (ground grid or camera mount) differs from the route's";
  }
  return nullptr;
}

void Route::reserve(std::size_t max_frames, int bins, int ground_bins) {
  capacity_ = max_frames;
  bins_ = bins;
  ground_bins_ = std::max(ground_bins, 0);
  clear();
  profile_time_s_.reserve(max_frames);
  profile_distance_m_.reserve(max_frames);
  profile_pose_command_.reserve(max_frames);
  profile_vector_.reserve(max_frames);
  vector_time_s_.reserve(max_frames);
  vector_distance_m_.reserve(max_frames);
  vector_selection_.reserve(max_frames);
  codes_.reserve(max_frames * static_cast<std::size_t>(std::max(bins, 0)));
  scales_.reserve(max_frames);
  ground_codes_.reserve(max_frames * static_cast<std::size_t>(ground_bins_));
  ground_scales_.reserve(ground_bins_ > 0 ? max_frames : 0);
}

void Route::clear() {
  profile_time_s_.clear();
  profile_distance_m_.clear();
  profile_pose_command_.clear();
  profile_vector_.clear();
  vector_time_s_.clear();
  vector_distance_m_.clear();
  vector_selection_.clear();
  codes_.clear();
  scales_.clear();
  ground_codes_.clear();
  ground_scales_.clear();
}

bool Route::appendProfile(double time_s, double distance_m, const msg::Pose2& pose,
                          const msg::Twist& command) {
  if (profile_distance_m_.size() >= capacity_) {
    return false;
  }
  profile_time_s_.push_back(time_s);
  profile_distance_m_.push_back(distance_m);
  profile_pose_command_.push_back(
      PoseCommand{static_cast<float>(pose.x_m), static_cast<float>(pose.y_m),
                  static_cast<float>(pose.theta_rad), static_cast<float>(command.linear_mps),
                  static_cast<float>(command.angular_radps)});
  profile_vector_.push_back(kNoVector);
  return true;
}

bool Route::appendVector(double time_s, double distance_m,
                         std::span<const core::ChangeValue> vector,
                         std::span<const core::ChangeValue> ground_vector) {
  if (vector_distance_m_.size() >= capacity_ || vector.size() != static_cast<std::size_t>(bins_) ||
      ground_vector.size() != static_cast<std::size_t>(ground_bins_) ||
      profile_distance_m_.empty() || profile_vector_.back() != kNoVector) {
    return false;
  }
  profile_vector_.back() = static_cast<std::uint32_t>(vector_distance_m_.size());
  vector_time_s_.push_back(time_s);
  vector_distance_m_.push_back(distance_m);
  vector_selection_.push_back(static_cast<std::uint32_t>(profile_distance_m_.size() - 1));
  codes_.resize(codes_.size() + vector.size());  // within the reserved capacity
  scales_.push_back(
      core::encodeChangeVector(vector, std::span<std::uint16_t>(codes_).last(vector.size())));
  if (ground_bins_ > 0) {
    ground_codes_.resize(ground_codes_.size() + ground_vector.size());
    ground_scales_.push_back(core::encodeChangeVector(
        ground_vector, std::span<std::uint16_t>(ground_codes_).last(ground_vector.size())));
  }
  return true;
}

RouteFrameRecord Route::record(std::size_t profile_index) const {
  RouteFrameRecord r;
  r.time_s = profile_time_s_[profile_index];
  r.distance_m = profile_distance_m_[profile_index];
  const PoseCommand& e = profile_pose_command_[profile_index];
  r.x_m = e.x_m;
  r.y_m = e.y_m;
  r.theta_rad = e.theta_rad;
  r.linear_mps = e.linear_mps;
  r.angular_radps = e.angular_radps;
  r.bins = static_cast<std::uint16_t>(bins_);
  r.ground_bins = static_cast<std::uint16_t>(ground_bins_);
  r.selection_index = static_cast<std::uint32_t>(profile_index);
  const std::uint32_t v = profile_vector_[profile_index];
  if (v == kNoVector || !recordable()) {
    return r;
  }
  r.has_vector = true;
  r.vector_time_s = vector_time_s_[v];
  r.vector_distance_m = vector_distance_m_[v];
  const auto d = static_cast<std::size_t>(bins_);
  const auto g = static_cast<std::size_t>(ground_bins_);
  std::copy_n(codes_.begin() + static_cast<std::ptrdiff_t>(v * d), d, r.codes.begin());
  r.scale = scales_[v];
  if (g > 0) {
    std::copy_n(ground_codes_.begin() + static_cast<std::ptrdiff_t>(v * g), g,
                r.ground_codes.begin());
    r.ground_scale = ground_scales_[v];
  }
  return r;
}

bool Route::append(const RouteFrameRecord& frame) {
  if (profile_distance_m_.size() >= capacity_ || !recordable() ||
      frame.bins != static_cast<std::uint16_t>(bins_) ||
      frame.ground_bins != static_cast<std::uint16_t>(ground_bins_)) {
    return false;
  }
  if (frame.has_vector && (frame.selection_index != profile_distance_m_.size() ||
                           vector_distance_m_.size() >= capacity_)) {
    return false;
  }
  profile_time_s_.push_back(frame.time_s);
  profile_distance_m_.push_back(frame.distance_m);
  profile_pose_command_.push_back(
      PoseCommand{frame.x_m, frame.y_m, frame.theta_rad, frame.linear_mps, frame.angular_radps});
  profile_vector_.push_back(kNoVector);
  if (!frame.has_vector) {
    return true;
  }
  profile_vector_.back() = static_cast<std::uint32_t>(vector_distance_m_.size());
  vector_time_s_.push_back(frame.vector_time_s);
  vector_distance_m_.push_back(frame.vector_distance_m);
  vector_selection_.push_back(frame.selection_index);
  const auto d = static_cast<std::ptrdiff_t>(bins_);
  codes_.insert(codes_.end(), frame.codes.begin(), frame.codes.begin() + d);  // reserved
  scales_.push_back(frame.scale);
  if (ground_bins_ > 0) {
    const auto g = static_cast<std::ptrdiff_t>(ground_bins_);
    ground_codes_.insert(ground_codes_.end(), frame.ground_codes.begin(),
                         frame.ground_codes.begin() + g);
    ground_scales_.push_back(frame.ground_scale);
  }
  return true;
}

double Route::length_m() const {
  return profile_distance_m_.empty() ? 0.0 : profile_distance_m_.back();
}

std::size_t Route::bytesPerFrame() const {
  const auto coded = [](int bins) {
    return bins > 0 ? static_cast<std::size_t>(bins) * sizeof(std::uint16_t) + sizeof(float) : 0;
  };
  return 2 * sizeof(double) + sizeof(PoseCommand) + sizeof(std::uint32_t) + 2 * sizeof(double) +
         sizeof(std::uint32_t) + coded(bins_) + coded(ground_bins_);
}

msg::Pose2 Route::pose(std::size_t i) const {
  const PoseCommand& e = profile_pose_command_[i];
  return msg::Pose2{static_cast<double>(e.x_m), static_cast<double>(e.y_m),
                    static_cast<double>(e.theta_rad)};
}

msg::Twist Route::command(std::size_t i) const {
  const PoseCommand& e = profile_pose_command_[i];
  return msg::Twist{static_cast<double>(e.linear_mps), static_cast<double>(e.angular_radps)};
}

core::TeachRoute Route::teachRoute() const {
  core::TeachRoute teach;
  teach.track.time_s = vector_time_s_;
  teach.track.distance_m = vector_distance_m_;
  teach.track.selection_index = vector_selection_;
  teach.bins = bins_;
  teach.codes = codes_;
  teach.scales = scales_;
  return teach;
}

void Route::vector(std::size_t i, std::span<core::ChangeValue> out) const {
  const auto d = static_cast<std::size_t>(bins_);
  core::decodeChangeVector(std::span<const std::uint16_t>(codes_).subspan(i * d, d), scales_[i],
                           out);
}

void Route::groundVector(std::size_t i, std::span<core::ChangeValue> out) const {
  const auto g = static_cast<std::size_t>(ground_bins_);
  core::decodeChangeVector(std::span<const std::uint16_t>(ground_codes_).subspan(i * g, g),
                           ground_scales_[i], out);
}

ProfileCursor::Sample ProfileCursor::at(double distance_m) {
  const auto distances = route_->profileDistance_m();
  const std::size_t n = distances.size();
  // Move forward while the next entry is still at or before the distance. A lookup behind the
  // cursor (never in a forward replay) restarts from the beginning.
  if (index_ >= n || distances[index_] > distance_m) {
    index_ = 0;
  }
  while (index_ + 1 < n && distances[index_ + 1] <= distance_m) {
    ++index_;
  }
  const std::size_t i = index_;
  if (i + 1 >= n || distance_m <= distances[i]) {
    return Sample{route_->command(i), route_->pose(i)};
  }
  const double span = distances[i + 1] - distances[i];
  const double a = span > 0.0 ? (distance_m - distances[i]) / span : 0.0;
  const msg::Twist c0 = route_->command(i);
  const msg::Twist c1 = route_->command(i + 1);
  const msg::Pose2 p0 = route_->pose(i);
  const msg::Pose2 p1 = route_->pose(i + 1);
  Sample out;
  out.command.linear_mps = c0.linear_mps + a * (c1.linear_mps - c0.linear_mps);
  out.command.angular_radps = c0.angular_radps + a * (c1.angular_radps - c0.angular_radps);
  out.pose.x_m = p0.x_m + a * (p1.x_m - p0.x_m);
  out.pose.y_m = p0.y_m + a * (p1.y_m - p0.y_m);
  out.pose.theta_rad = wrapAngle(p0.theta_rad + a * wrapAngle(p1.theta_rad - p0.theta_rad));
  return out;
}

}  // namespace divsnav::nav
