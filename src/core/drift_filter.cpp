#include "divsnav/core/drift_filter.h"

#include <algorithm>
#include <cmath>

namespace divsnav::core {

namespace {

bool positiveFinite(double value) {
  return std::isfinite(value) && value > 0.0;
}

}  // namespace

std::optional<std::string> validate(const DriftFilterParams& p) {
  if (!positiveFinite(p.initial_heading_std_rad) || !positiveFinite(p.initial_lateral_std_m)) {
    return "the drift filter's initial standard deviations must be positive";
  }
  if (!(std::isfinite(p.heading_process_std_rad) && p.heading_process_std_rad >= 0.0) ||
      !(std::isfinite(p.lateral_process_std_m) && p.lateral_process_std_m >= 0.0)) {
    return "the drift filter's process noise must be finite and not negative";
  }
  if (!positiveFinite(p.shift_std_rad) || !positiveFinite(p.ground_std_m)) {
    return "the drift filter's measurement standard deviations must be positive";
  }
  if (!(std::isfinite(p.shift_lateral_rad_per_m) && p.shift_lateral_rad_per_m >= 0.0)) {
    return "the drift filter's shift_lateral must be finite and not negative";
  }
  if (!(p.min_confidence > 0.0 && p.min_confidence <= 1.0)) {
    return "the drift filter's confidence floor must be in (0, 1]";
  }
  if (!positiveFinite(p.gate_sigma)) {
    return "the drift filter's gate must be positive";
  }
  if (p.reset_after_rejections < 1) {
    return "the drift filter's reset_after_rejections must be at least 1";
  }
  return std::nullopt;
}

void DriftFilter::reset(const DriftFilterParams& params) {
  params_ = params;
  x_[0] = 0.0;
  x_[1] = 0.0;
  p_[0] = params.initial_heading_std_rad * params.initial_heading_std_rad;
  p_[1] = 0.0;
  p_[2] = params.initial_lateral_std_m * params.initial_lateral_std_m;
  last_mahalanobis2_ = 0.0;
  accepted_ = 0;
  rejected_ = 0;
  covariance_resets_ = 0;
  rejected_run_ = 0;
}

void DriftFilter::predict(double distance_m, double heading_change_rad) {
  const double ds = std::max(0.0, distance_m);
  const double psi_before = x_[0];
  x_[0] += heading_change_rad;
  const double psi_mid = 0.5 * (psi_before + x_[0]);
  x_[1] += ds * std::sin(psi_mid);
  // F = [[1, 0], [c, 1]] with c = ds·cos ψ_mid: P ← F P Fᵀ + Q.
  const double c = ds * std::cos(psi_mid);
  const double pp = p_[0];
  const double py = p_[1];
  const double yy = p_[2];
  p_[0] = pp + params_.heading_process_std_rad * params_.heading_process_std_rad * ds;
  p_[1] = py + c * pp;
  p_[2] = yy + 2.0 * c * py + c * c * pp +
          params_.lateral_process_std_m * params_.lateral_process_std_m * ds;
}

FilterVerdict DriftFilter::update(double h0, double h1, double offset, double z, double r) {
  const double innovation = z - (h0 * x_[0] + h1 * x_[1] + offset);
  // P·hᵀ and S = h P hᵀ + r.
  const double ph0 = p_[0] * h0 + p_[1] * h1;
  const double ph1 = p_[1] * h0 + p_[2] * h1;
  const double s = h0 * ph0 + h1 * ph1 + r;
  last_mahalanobis2_ = innovation * innovation / s;
  if (!std::isfinite(last_mahalanobis2_) ||
      last_mahalanobis2_ > params_.gate_sigma * params_.gate_sigma) {
    ++rejected_;
    if (++rejected_run_ >= params_.reset_after_rejections) {
      // No measurement agrees with the state: keep its mean, forget its confidence.
      rejected_run_ = 0;
      ++covariance_resets_;
      p_[0] = std::max(p_[0], params_.initial_heading_std_rad * params_.initial_heading_std_rad);
      p_[1] = 0.0;
      p_[2] = std::max(p_[2], params_.initial_lateral_std_m * params_.initial_lateral_std_m);
    }
    return FilterVerdict::kRejected;
  }
  rejected_run_ = 0;
  ++accepted_;
  const double k0 = ph0 / s;
  const double k1 = ph1 / s;
  x_[0] += k0 * innovation;
  x_[1] += k1 * innovation;
  // Joseph-free form P ← P − K S Kᵀ, kept symmetric by storing one off-diagonal term.
  p_[0] -= k0 * ph0;
  p_[1] -= k0 * ph1;
  p_[2] -= k1 * ph1;
  p_[0] = std::max(p_[0], 1e-12);
  p_[2] = std::max(p_[2], 1e-12);
  return FilterVerdict::kAccepted;
}

FilterVerdict DriftFilter::updateShift(double shift_rad, double reference_rad, double confidence) {
  const double c = std::clamp(confidence, params_.min_confidence, 1.0);
  const double r = params_.shift_std_rad * params_.shift_std_rad / (c * c);
  return update(1.0, params_.shift_lateral_rad_per_m, reference_rad, shift_rad, r);
}

FilterVerdict DriftFilter::updateGround(double lateral_m, double lookahead_m, double reference_rad,
                                        double confidence) {
  const double c = std::clamp(confidence, params_.min_confidence, 1.0);
  const double r = params_.ground_std_m * params_.ground_std_m / (c * c);
  return update(lookahead_m, 1.0, lookahead_m * reference_rad, lateral_m, r);
}

double DriftFilter::headingStd_rad() const {
  return std::sqrt(std::max(p_[0], 0.0));
}

double DriftFilter::lateralStd_m() const {
  return std::sqrt(std::max(p_[2], 0.0));
}

}  // namespace divsnav::core
