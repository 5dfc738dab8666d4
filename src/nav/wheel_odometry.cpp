#include "divsnav/nav/wheel_odometry.h"

#include <cmath>

namespace divsnav::nav {

namespace {

/// b − a modulo 2^32, as a signed step (well defined for any pair of int32 values).
std::int64_t wrappedStep(std::int32_t a, std::int32_t b) {
  const std::uint32_t d = static_cast<std::uint32_t>(b) - static_cast<std::uint32_t>(a);
  return d >= 0x80000000u ? static_cast<std::int64_t>(d) - 4294967296LL
                          : static_cast<std::int64_t>(d);
}

}  // namespace

void WheelOdometry::reset() {
  referenced_ = false;
  pose_ = {};
  distance_m_ = 0.0;
  signed_distance_m_ = 0.0;
}

bool WheelOdometry::update(std::int32_t left_counts, std::int32_t right_counts) {
  if (!referenced_) {
    left_ref_ = left_counts;
    right_ref_ = right_counts;
    referenced_ = true;
    return false;
  }
  const double dl_rad =
      static_cast<double>(wrappedStep(left_ref_, left_counts)) * config_.rad_per_count;
  const double dr_rad =
      static_cast<double>(wrappedStep(right_ref_, right_counts)) * config_.rad_per_count;
  left_ref_ = left_counts;
  right_ref_ = right_counts;
  if (std::abs(dl_rad) > config_.max_step_rad || std::abs(dr_rad) > config_.max_step_rad) {
    ++resets_;
    return false;
  }
  const double sl = dl_rad * config_.geometry.left_wheel_radius_m;
  const double sr = dr_rad * config_.geometry.right_wheel_radius_m;
  const double ds = 0.5 * (sl + sr);
  const double dtheta = (sr - sl) / config_.geometry.track_width_m;
  // Exact arc: chord length ds·sinc(dθ/2) along the mean heading θ + dθ/2.
  const double half = 0.5 * dtheta;
  const double sinc = std::abs(half) < 1e-9 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const double heading = pose_.theta_rad + half;
  pose_.x_m += ds * sinc * std::cos(heading);
  pose_.y_m += ds * sinc * std::sin(heading);
  pose_.theta_rad += dtheta;
  distance_m_ += std::abs(ds);
  signed_distance_m_ += ds;
  return true;
}

}  // namespace divsnav::nav
