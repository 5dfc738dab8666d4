#include "divsnav/nav/route.h"

#include <algorithm>

namespace divsnav::nav {

void Route::reserve(std::size_t max_frames, int bins) {
  capacity_ = max_frames;
  bins_ = bins;
  profile_time_s_.clear();
  profile_distance_m_.clear();
  profile_pose_command_.clear();
  vector_time_s_.clear();
  vector_distance_m_.clear();
  vectors_.clear();
  profile_time_s_.reserve(max_frames);
  profile_distance_m_.reserve(max_frames);
  profile_pose_command_.reserve(max_frames);
  vector_time_s_.reserve(max_frames);
  vector_distance_m_.reserve(max_frames);
  vectors_.reserve(max_frames * static_cast<std::size_t>(std::max(bins, 0)));
}

void Route::clear() {
  profile_time_s_.clear();
  profile_distance_m_.clear();
  profile_pose_command_.clear();
  vector_time_s_.clear();
  vector_distance_m_.clear();
  vectors_.clear();
}

bool Route::appendProfile(double time_s, double distance_m, const Pose2& pose,
                          const VelocityCommand& command) {
  if (profile_distance_m_.size() >= capacity_) {
    return false;
  }
  profile_time_s_.push_back(time_s);
  profile_distance_m_.push_back(distance_m);
  profile_pose_command_.push_back(
      PoseCommand{static_cast<float>(pose.x_m), static_cast<float>(pose.y_m),
                  static_cast<float>(pose.theta_rad), static_cast<float>(command.linear_mps),
                  static_cast<float>(command.angular_radps)});
  return true;
}

bool Route::appendVector(double time_s, double distance_m,
                         std::span<const core::ChangeValue> vector) {
  if (vector_distance_m_.size() >= capacity_ || vector.size() != static_cast<std::size_t>(bins_)) {
    return false;
  }
  vector_time_s_.push_back(time_s);
  vector_distance_m_.push_back(distance_m);
  vectors_.insert(vectors_.end(), vector.begin(), vector.end());
  return true;
}

double Route::length_m() const {
  return profile_distance_m_.empty() ? 0.0 : profile_distance_m_.back();
}

std::size_t Route::bytesPerFrame() const {
  return 2 * sizeof(double) + sizeof(PoseCommand) + 2 * sizeof(double) +
         static_cast<std::size_t>(bins_) * sizeof(core::ChangeValue);
}

Pose2 Route::pose(std::size_t i) const {
  const PoseCommand& e = profile_pose_command_[i];
  return Pose2{e.x_m, e.y_m, e.theta_rad};
}

VelocityCommand Route::command(std::size_t i) const {
  const PoseCommand& e = profile_pose_command_[i];
  return VelocityCommand{e.linear_mps, e.angular_radps};
}

core::TeachRoute Route::teachRoute() const {
  core::TeachRoute teach;
  teach.track.time_s = vector_time_s_;
  teach.track.distance_m = vector_distance_m_;
  teach.vectors = vectors_;
  teach.bins = bins_;
  return teach;
}

std::span<const core::ChangeValue> Route::vector(std::size_t i) const {
  return std::span<const core::ChangeValue>(vectors_).subspan(i * static_cast<std::size_t>(bins_),
                                                              static_cast<std::size_t>(bins_));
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
  const VelocityCommand c0 = route_->command(i);
  const VelocityCommand c1 = route_->command(i + 1);
  const Pose2 p0 = route_->pose(i);
  const Pose2 p1 = route_->pose(i + 1);
  Sample out;
  out.command.linear_mps = c0.linear_mps + a * (c1.linear_mps - c0.linear_mps);
  out.command.angular_radps = c0.angular_radps + a * (c1.angular_radps - c0.angular_radps);
  out.pose.x_m = p0.x_m + a * (p1.x_m - p0.x_m);
  out.pose.y_m = p0.y_m + a * (p1.y_m - p0.y_m);
  out.pose.theta_rad = wrapAngle(p0.theta_rad + a * wrapAngle(p1.theta_rad - p0.theta_rad));
  return out;
}

}  // namespace divsnav::nav
