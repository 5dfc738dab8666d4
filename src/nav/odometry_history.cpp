#include "divsnav/nav/odometry_history.h"

#include "divsnav/nav/nav_types.h"

namespace divsnav::nav {

std::optional<std::string> OdometryHistory::configure(std::size_t capacity,
                                                      std::int64_t max_hold_ns) {
  if (capacity < 2) {
    return "odometry history: capacity must be at least 2 samples";
  }
  if (max_hold_ns < 0) {
    return "odometry history: max_hold_ns must be >= 0";
  }
  samples_.assign(capacity, msg::Odometry{});
  max_hold_ns_ = max_hold_ns;
  clear();
  return std::nullopt;
}

void OdometryHistory::clear() {
  head_ = 0;
  size_ = 0;
}

bool OdometryHistory::push(const msg::Odometry& sample) {
  if (samples_.empty() || (size_ > 0 && sample.timestamp_ns < newest().timestamp_ns)) {
    ++refused_;
    return false;
  }
  if (size_ == samples_.size()) {
    samples_[head_] = sample;
    head_ = (head_ + 1) % samples_.size();
  } else {
    samples_[(head_ + size_) % samples_.size()] = sample;
    ++size_;
  }
  return true;
}

OdometryLookup OdometryHistory::at(std::int64_t timestamp_ns) const {
  OdometryLookup out;
  if (size_ == 0) {
    out.odometry.timestamp_ns = timestamp_ns;
    return out;
  }
  if (timestamp_ns < oldest().timestamp_ns) {
    out.status = OdometryLookupStatus::kTooOld;
    out.odometry = oldest();
  } else if (timestamp_ns >= newest().timestamp_ns) {
    out.status = timestamp_ns - newest().timestamp_ns <= max_hold_ns_
                     ? OdometryLookupStatus::kHeld
                     : OdometryLookupStatus::kStale;
    if (timestamp_ns == newest().timestamp_ns) {
      out.status = OdometryLookupStatus::kInterpolated;
    }
    out.odometry = newest();
  } else {
    // First sample newer than the asked time: lo < hi, sample(lo) ≤ t < sample(hi).
    std::size_t lo = 0;
    std::size_t hi = size_ - 1;
    while (hi - lo > 1) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (sample(mid).timestamp_ns <= timestamp_ns) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    const msg::Odometry& a = sample(lo);
    const msg::Odometry& b = sample(hi);
    const double f = static_cast<double>(timestamp_ns - a.timestamp_ns) /
                     static_cast<double>(b.timestamp_ns - a.timestamp_ns);
    out.status = OdometryLookupStatus::kInterpolated;
    out.odometry.distance_m = a.distance_m + f * (b.distance_m - a.distance_m);
    out.odometry.pose.x_m = a.pose.x_m + f * (b.pose.x_m - a.pose.x_m);
    out.odometry.pose.y_m = a.pose.y_m + f * (b.pose.y_m - a.pose.y_m);
    out.odometry.pose.theta_rad =
        wrapAngle(a.pose.theta_rad + f * wrapAngle(b.pose.theta_rad - a.pose.theta_rad));
  }
  out.odometry.timestamp_ns = timestamp_ns;
  return out;
}

}  // namespace divsnav::nav
