#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "divsnav/core/params.h"

namespace divsnav::core {

/// \brief Where a selected frame sits along its step (teach or replay), since the step began.
struct StepPosition {
  std::size_t index = 0;    ///< selection index k: selected frames before this one in the step
  double time_s = 0.0;      ///< time since the start of the step, seconds
  double distance_m = 0.0;  ///< travelled distance since the start of the step, metres
};

/// \brief The teach step's frame positions, as recorded (non-decreasing time, distance and
/// selection index).
struct TeachTrack {
  std::span<const double> time_s;      ///< per teach frame, seconds since the teach start
  std::span<const double> distance_m;  ///< per teach frame, metres since the teach start
  /// Per teach frame, its selection index k in the teach (selected frames before it, counting
  /// those that had no change vector). Empty: frame i of the track has index i.
  std::span<const std::uint32_t> selection_index;
  [[nodiscard]] std::size_t size() const { return distance_m.size(); }
};

/// \brief Frame correspondence c(t_t, t_r, k) by index, time or distance (eqs. 11–13).
///
/// Returns the teach frame whose selection index, time or distance is closest to the replay
/// frame's
/// (ties go to the later teach frame), and never one earlier than the previous answer (the
/// monotonic clamp). Because the answer never moves backwards, each call costs amortised O(1),
/// independent of the route length. reset() starts again from teach frame 0.
///
/// kVisual needs the change vectors and is carried out by DriftEstimator; here it pairs by
/// distance, which gives the visual search its expected position.
///
/// Real-time safe. Not thread-safe.
class Correspondence {
 public:
  explicit Correspondence(CorrespondenceMode mode = CorrespondenceMode::kDistance) : mode_(mode) {}

  /// \brief The teach frame corresponding to \a replay. \a teach must not be empty.
  [[nodiscard]] std::size_t match(const TeachTrack& teach, const StepPosition& replay);

  /// \brief Forgets the clamp: the next match may return any teach frame from 0.
  void reset() { last_ = 0; }

  [[nodiscard]] CorrespondenceMode mode() const { return mode_; }

 private:
  CorrespondenceMode mode_;
  std::size_t last_ = 0;
};

}  // namespace divsnav::core
