#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/shift_estimator.h"

namespace divsnav::core {

/// \brief A lateral offset read from the floor (see GroundProfile).
struct GroundLateral {
  bool valid = false;       ///< false when the vectors could not be compared
  double lateral_m = 0.0;   ///< L: the floor ahead sits this far to the right, i.e. the robot
                            ///< is this far left of the teach (+ = left), metres
  double shift_bins = 0.0;  ///< the same as a sub-bin shift of the ground vector
  double confidence = 0.0;  ///< peak margin per window pair, 0 (ambiguous) … 1 (clear)
};

/// \brief Compares a teach and a replay ground vector: WINC (eq. 9, the same ShiftEstimator as
/// the change vectors), then the highest peak within ±max_offset — of 0 and, when the caller
/// expects an offset (a search centre c), also of c: the range [min(0, c) − max_offset,
/// max(0, c) + max_offset] — refined to a fraction of a bin by the parabola through the peak
/// and its two neighbours.
///
/// s > 0 (replay content to the right) means the robot is left of the teach: lateral_m =
/// s · bin width. Confidence as ShiftSelector defines it, with rivals searched within the same
/// range. configure() allocates; estimate() is real-time safe. Not thread-safe.
class GroundLateralEstimator {
 public:
  /// \brief Prepares for \a bins-value vectors of \a bin_width_m metres per bin, WINC windows
  /// of \a window bins, offsets up to \a max_offset_m. \return std::nullopt or why not.
  [[nodiscard]] std::optional<std::string> configure(int bins, int window, double bin_width_m,
                                                     double max_offset_m);
  /// \brief The lateral offset of \a replay against \a teach (both bins() values), searched
  /// within ±max_offset of 0 and of \a centre_m (metres, + = left: where the caller expects
  /// it). The centre is rounded to whole bins and clamped to ±max_offset, and to the shifts
  /// whose windows still overlap, so the search never reaches further than 2·max_offset; 0 (the
  /// default, or a centre that rounds to 0 bins) searches ±max_offset alone. Around 0 is always
  /// searched: a wrong centre adds rivals, it never hides an offset near 0.
  [[nodiscard]] GroundLateral estimate(std::span<const ChangeValue> teach,
                                       std::span<const ChangeValue> replay, double centre_m = 0.0);
  /// \brief The search centre of the last estimate(), whole bins (see estimate()).
  [[nodiscard]] int searchCentre_bins() const { return centre_bins_; }
  [[nodiscard]] int bins() const { return winc_.bins(); }
  /// \brief The shift vector of the last estimate (2·bins−1 values, index s + bins − 1).
  [[nodiscard]] std::span<const double> shiftVector() const { return shift_vector_; }

 private:
  ShiftEstimator winc_;
  double bin_width_m_ = 0.0;
  int max_shift_bins_ = 0;
  int max_centre_bins_ = 0;  // |centre| ≤ this: the search stays within overlapping windows
  int centre_bins_ = 0;
  std::vector<double> shift_vector_;
  std::vector<int> pair_counts_;
};

}  // namespace divsnav::core
