#pragma once

#include <span>

#include "divsnav/core/params.h"
#include "divsnav/core/units.h"

namespace divsnav::core {

/// \brief A definite shift chosen from a shift vector, with its confidence.
struct ShiftEstimate {
  bool valid = false;       ///< false: no estimate (a flat shift vector); the rest is 0
  int shift_columns = 0;    ///< s, change-vector columns (see ShiftEstimator for the sign)
  double confidence = 0.0;  ///< peak margin per window pair, 0 (ambiguous) … 1 (clear)
};

/// \brief The heading a shift of one change-vector column reads, radians, for a camera of
/// horizontal field of view \a hfov_deg (> 0) whose image is binned into \a bins (> 0) columns:
/// the angle a column spans, hfov/d (beyond the paper: the g_θ of eq. 15 is the law's gain,
/// not this scale). In a pinhole image a column spans more near the centre than at the edges,
/// and a turn moves the whole image by their mean: hfov/d is within 1 % of it at a 60° field of
/// view, 5 % at 90°.
[[nodiscard]] inline double columnAngle_rad(double hfov_deg, int bins) {
  return hfov_deg * kRadPerDeg / bins;
}

/// \brief Shift selection over successive shift vectors (Fig. 5).
///
/// Only reachable entries (N(s) > 0: some window pair produces that shift) are ever selected.
/// A shift vector whose reachable entries are all equal, or whose best mean correlation per
/// window pair S[s]/N(s) does not exceed kMinPeakCorrelation, carries no estimate — what a
/// stalled camera, a lens cap, darkness, saturation or a blank wall give (every window flat,
/// S = 0) — and select() returns an invalid estimate without touching the hill climb's state.
///
/// Argmax mode takes the first maximum of every vector. Hill-climb mode takes the argmax at
/// the first vector after every time zero; afterwards it starts from the previous estimate and
/// moves one column at a time to the higher neighbour while that neighbour is strictly higher,
/// stopping at the local maximum (equal neighbours: toward the global maximum).
///
/// Confidence = (S[ŝ] − max_{|s−ŝ|>2} S[s]) / N(ŝ), clipped to [0, 1], where N(ŝ) is the
/// number of window pairs summed into S[ŝ]: how much better, per correlation, the chosen peak
/// is than the best rival away from it.
///
/// State: fresh (after construction or reset()) → tracking. Real-time safe. Not thread-safe.
class ShiftSelector {
 public:
  explicit ShiftSelector(ShiftSelection mode = ShiftSelection::kHillClimb) : mode_(mode) {}

  /// \brief Chooses the shift of \a shift_vector (2d−1 values, index s + d − 1).
  /// \param[in] pair_counts N(s) for each entry of the vector (same layout).
  [[nodiscard]] ShiftEstimate select(std::span<const double> shift_vector,
                                     std::span<const int> pair_counts);

  /// \brief Time zero: the next selection starts again from the argmax.
  void reset() { has_previous_ = false; }

  [[nodiscard]] ShiftSelection mode() const { return mode_; }

  /// \brief Noise floor: a peak whose mean correlation per window pair is at most this is no
  /// estimate (a Pearson correlation, −1 … 1).
  static constexpr double kMinPeakCorrelation = 1e-6;

 private:
  ShiftSelection mode_;
  bool has_previous_ = false;
  int previous_index_ = 0;
};

}  // namespace divsnav::core
