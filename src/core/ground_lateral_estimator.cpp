#include "divsnav/core/ground_lateral_estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace divsnav::core {

std::optional<std::string> GroundLateralEstimator::configure(int bins, int window,
                                                             double bin_width_m,
                                                             double max_offset_m) {
  if (auto error = winc_.configure(bins, window)) {
    return error;
  }
  if (!(bin_width_m > 0.0) || !(max_offset_m > 0.0)) {
    return "the ground bin width and the largest offset must be positive";
  }
  bin_width_m_ = bin_width_m;
  max_shift_bins_ =
      std::clamp(static_cast<int>(std::ceil(max_offset_m / bin_width_m)), 1, bins - window);
  max_centre_bins_ = std::min(max_shift_bins_, bins - window - max_shift_bins_);
  centre_bins_ = 0;
  shift_vector_.assign(static_cast<std::size_t>(winc_.shiftVectorSize()), 0.0);
  pair_counts_.resize(shift_vector_.size());
  for (int i = 0; i < winc_.shiftVectorSize(); ++i) {
    pair_counts_[static_cast<std::size_t>(i)] = winc_.pairCount(i - (bins - 1));
  }
  return std::nullopt;
}

GroundLateral GroundLateralEstimator::estimate(std::span<const ChangeValue> teach,
                                               std::span<const ChangeValue> replay,
                                               double centre_m) {
  GroundLateral out;
  centre_bins_ = 0;
  const auto bins = static_cast<std::size_t>(winc_.bins());
  if (bins == 0 || teach.size() != bins || replay.size() != bins) {
    return out;
  }
  winc_.estimate(teach, replay, shift_vector_);
  const int centre = winc_.bins() - 1;
  const auto at = [&](int s) {
    const int index = s + centre;
    return shift_vector_[static_cast<std::size_t>(index)];
  };
  // ±max_shift around 0 and around the centre: one range, as |centre| ≤ max_shift. A NaN or
  // infinite centre searches around 0 alone.
  const double centre_bins = centre_m / bin_width_m_;
  if (std::isfinite(centre_bins)) {
    centre_bins_ =
        static_cast<int>(std::lround(std::clamp(centre_bins, -static_cast<double>(max_centre_bins_),
                                                static_cast<double>(max_centre_bins_))));
  }
  const int lowest = std::min(0, centre_bins_) - max_shift_bins_;
  const int highest = std::max(0, centre_bins_) + max_shift_bins_;
  int best = 0;
  for (int s = lowest; s <= highest; ++s) {
    if (at(s) > at(best)) {
      best = s;
    }
  }
  double rival = -1e300;
  for (int s = lowest; s <= highest; ++s) {
    if (std::abs(s - best) > 2) {
      rival = std::max(rival, at(s));
    }
  }
  double fraction = 0.0;
  if (best > lowest && best < highest) {
    const double left = at(best - 1);
    const double peak = at(best);
    const double right = at(best + 1);
    const double curvature = left - 2.0 * peak + right;
    if (curvature < 0.0) {
      fraction = std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5);
    }
  }
  const int best_index = best + centre;
  const int pairs = pair_counts_[static_cast<std::size_t>(best_index)];
  out.valid = pairs > 0;
  out.shift_bins = best + fraction;
  out.lateral_m = out.shift_bins * bin_width_m_;
  if (pairs > 0) {
    out.confidence = std::clamp((at(best) - rival) / pairs, 0.0, 1.0);
  }
  return out;
}

}  // namespace divsnav::core
