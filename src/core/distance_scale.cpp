#include "divsnav/core/distance_scale.h"

#include <algorithm>
#include <cmath>

namespace divsnav::core {

void DistanceScale::reset() {
  sum_dd_ = 0.0;
  sum_dg_ = 0.0;
  slope_ = 0.0;
  readings_ = 0;
}

bool DistanceScale::offer(double odometry_m, double route_m) {
  if (!std::isfinite(odometry_m) || !std::isfinite(route_m) ||
      odometry_m < params_.min_distance_m) {
    return false;
  }
  const double gap_m = route_m - odometry_m;
  if (readings_ >= params_.min_readings && std::abs(gap_m - slope_ * odometry_m) > params_.gate_m) {
    return false;
  }
  sum_dd_ += odometry_m * odometry_m;
  sum_dg_ += odometry_m * gap_m;
  ++readings_;
  slope_ = std::clamp(sum_dg_ / sum_dd_, -params_.max_error, params_.max_error);
  return true;
}

}  // namespace divsnav::core
