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
      !(std::isfinite(p.lateral_process_std_m) && p.lateral_process_std_m >= 0.0) ||
      !(std::isfinite(p.bias_process_std_rad_per_m) && p.bias_process_std_rad_per_m >= 0.0)) {
    return "the drift filter's process noise must be finite and not negative";
  }
  if (!(std::isfinite(p.initial_bias_std_rad_per_m) && p.initial_bias_std_rad_per_m >= 0.0)) {
    return "the drift filter's initial bias deviation must be finite and not negative";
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
  x_[2] = 0.0;
  p_[kPsiPsi] = params.initial_heading_std_rad * params.initial_heading_std_rad;
  p_[kPsiY] = 0.0;
  p_[kPsiB] = 0.0;
  p_[kYY] = params.initial_lateral_std_m * params.initial_lateral_std_m;
  p_[kYB] = 0.0;
  p_[kBB] = params.initial_bias_std_rad_per_m * params.initial_bias_std_rad_per_m;
  last_mahalanobis2_ = 0.0;
  accepted_ = 0;
  rejected_ = 0;
  covariance_resets_ = 0;
  rejected_run_ = 0;
  learn_bias_ = true;
}

void DriftFilter::predict(double distance_m, double heading_change_rad) {
  const double ds = std::max(0.0, distance_m);
  const double psi_before = x_[0];
  x_[0] += heading_change_rad + x_[2] * ds;
  const double psi_mid = 0.5 * (psi_before + x_[0]);
  x_[1] += ds * std::sin(psi_mid);
  // F = [[1, 0, ds], [c, 1, e], [0, 0, 1]] with c = ds·cos ψ_mid, e = c·ds/2 (ψ_mid moves by
  // b·ds/2): P ← F P Fᵀ + Q. (Without a bias state its terms are exact zeros: the sums below
  // then are the two-state filter's, bit for bit.)
  const double c = ds * std::cos(psi_mid);
  const double e = 0.5 * c * ds;
  const double pp = p_[kPsiPsi];
  const double py = p_[kPsiY];
  const double pb = p_[kPsiB];
  const double yy = p_[kYY];
  const double yb = p_[kYB];
  const double bb = p_[kBB];
  p_[kPsiPsi] = pp + 2.0 * ds * pb + ds * ds * bb +
                params_.heading_process_std_rad * params_.heading_process_std_rad * ds;
  p_[kPsiY] = py + c * pp + e * pb + ds * (c * pb + yb + e * bb);
  p_[kPsiB] = pb + ds * bb;
  p_[kYY] = yy + 2.0 * c * py + c * c * pp + (2.0 * c * e * pb + 2.0 * e * yb + e * e * bb) +
            params_.lateral_process_std_m * params_.lateral_process_std_m * ds;
  p_[kYB] = yb + c * pb + e * bb;
  p_[kBB] = bb + params_.bias_process_std_rad_per_m * params_.bias_process_std_rad_per_m * ds;
}

FilterVerdict DriftFilter::update(const double (&h)[3], double offset, double z, double r) {
  const double innovation = z - (h[0] * x_[0] + h[1] * x_[1] + h[2] * x_[2] + offset);
  // P·hᵀ and S = h P hᵀ + r.
  const double ph0 = p_[kPsiPsi] * h[0] + p_[kPsiY] * h[1] + p_[kPsiB] * h[2];
  const double ph1 = p_[kPsiY] * h[0] + p_[kYY] * h[1] + p_[kYB] * h[2];
  const double ph2 = p_[kPsiB] * h[0] + p_[kYB] * h[1] + p_[kBB] * h[2];
  const double s = h[0] * ph0 + h[1] * ph1 + h[2] * ph2 + r;
  last_mahalanobis2_ = innovation * innovation / s;
  if (!std::isfinite(last_mahalanobis2_) ||
      last_mahalanobis2_ > params_.gate_sigma * params_.gate_sigma) {
    ++rejected_;
    if (++rejected_run_ >= params_.reset_after_rejections) {
      // No measurement agrees with the state: keep its mean, forget its confidence in ψ and y
      // (b, learnt over metres, keeps its own variance but no longer ties them).
      rejected_run_ = 0;
      ++covariance_resets_;
      p_[kPsiPsi] =
          std::max(p_[kPsiPsi], params_.initial_heading_std_rad * params_.initial_heading_std_rad);
      p_[kPsiY] = 0.0;
      p_[kPsiB] = 0.0;
      p_[kYY] = std::max(p_[kYY], params_.initial_lateral_std_m * params_.initial_lateral_std_m);
      p_[kYB] = 0.0;
    }
    return FilterVerdict::kRejected;
  }
  rejected_run_ = 0;
  ++accepted_;
  const double k0 = ph0 / s;
  const double k1 = ph1 / s;
  // Without bias learning b's gain is 0 (a consider update): the rows of ψ and y change as
  // usual, b's variance does not.
  const double k2 = learn_bias_ ? ph2 / s : 0.0;
  x_[0] += k0 * innovation;
  x_[1] += k1 * innovation;
  x_[2] += k2 * innovation;
  // Joseph-free form P ← P − K S Kᵀ, kept symmetric by storing the upper triangle.
  p_[kPsiPsi] -= k0 * ph0;
  p_[kPsiY] -= k0 * ph1;
  p_[kPsiB] -= k0 * ph2;
  p_[kYY] -= k1 * ph1;
  p_[kYB] -= k1 * ph2;
  p_[kBB] -= k2 * ph2;
  p_[kPsiPsi] = std::max(p_[kPsiPsi], 1e-12);
  p_[kYY] = std::max(p_[kYY], 1e-12);
  p_[kBB] = std::max(p_[kBB], 0.0);
  return FilterVerdict::kAccepted;
}

FilterVerdict DriftFilter::updateHeading(double heading_rad, double std_rad) {
  if (!positiveFinite(std_rad) || !std::isfinite(heading_rad)) {
    return FilterVerdict::kNone;
  }
  const double h[3] = {1.0, 0.0, 0.0};
  return update(h, 0.0, heading_rad, std_rad * std_rad);
}

FilterVerdict DriftFilter::updateShift(double shift_rad, double reference_rad, double confidence,
                                       double lever_m) {
  const double c = std::clamp(confidence, params_.min_confidence, 1.0);
  const double r = params_.shift_std_rad * params_.shift_std_rad / (c * c);
  const double h[3] = {1.0, params_.shift_lateral_rad_per_m, -std::max(0.0, lever_m)};
  return update(h, reference_rad, shift_rad, r);
}

FilterVerdict DriftFilter::updateGround(double lateral_m, double lookahead_m, double reference_rad,
                                        double confidence, double lever_m) {
  const double c = std::clamp(confidence, params_.min_confidence, 1.0);
  const double r = params_.ground_std_m * params_.ground_std_m / (c * c);
  const double h[3] = {lookahead_m, 1.0, -lookahead_m * std::max(0.0, lever_m)};
  return update(h, lookahead_m * reference_rad, lateral_m, r);
}

double DriftFilter::headingStd_rad() const {
  return std::sqrt(std::max(p_[kPsiPsi], 0.0));
}

double DriftFilter::lateralStd_m() const {
  return std::sqrt(std::max(p_[kYY], 0.0));
}

double DriftFilter::biasStd_rad_per_m() const {
  return std::sqrt(std::max(p_[kBB], 0.0));
}

}  // namespace divsnav::core
