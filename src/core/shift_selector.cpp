#include "divsnav/core/shift_selector.h"

#include <algorithm>
#include <cstdlib>
#include <limits>

namespace divsnav::core {

ShiftEstimate ShiftSelector::select(std::span<const double> shift_vector,
                                    std::span<const int> pair_counts) {
  const int size = static_cast<int>(shift_vector.size());
  const int centre = (size - 1) / 2;
  const auto reachable = [&](int i) {
    return i >= 0 && i < size && pair_counts[static_cast<std::size_t>(i)] > 0;
  };
  // Unreachable entries (no window pair) rank below every reachable one: never selected, and
  // the hill climb never walks onto them.
  const auto at = [&](int i) {
    return reachable(i) ? shift_vector[static_cast<std::size_t>(i)]
                        : -std::numeric_limits<double>::infinity();
  };

  // The first maximum over the reachable entries, and whether anything stands out at all.
  int global = -1;
  double lowest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < size; ++i) {
    if (!reachable(i)) {
      continue;
    }
    lowest = std::min(lowest, at(i));
    if (global < 0 || at(i) > at(global)) {
      global = i;
    }
  }
  ShiftEstimate estimate;
  if (global < 0 || !(at(global) > lowest) ||
      at(global) <= kMinPeakCorrelation * pair_counts[static_cast<std::size_t>(global)]) {
    return estimate;  // a flat shift vector: no estimate, the climb keeps its state
  }

  int index = global;
  if (mode_ == ShiftSelection::kHillClimb && has_previous_ && reachable(previous_index_)) {
    index = previous_index_;
    for (;;) {
      const bool left_up = at(index - 1) > at(index);
      const bool right_up = at(index + 1) > at(index);
      if (left_up && right_up) {
        if (at(index - 1) != at(index + 1)) {
          index += at(index + 1) > at(index - 1) ? 1 : -1;
        } else {
          index += global > index ? 1 : -1;
        }
      } else if (left_up) {
        --index;
      } else if (right_up) {
        ++index;
      } else {
        break;
      }
    }
  }
  previous_index_ = index;
  has_previous_ = true;

  double rival = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < size; ++i) {
    if (std::abs(i - index) > 2 && reachable(i)) {
      rival = std::max(rival, at(i));
    }
  }
  estimate.valid = true;
  estimate.shift_columns = index - centre;
  const int pairs = pair_counts[static_cast<std::size_t>(index)];
  // No rival (a vector too short to have one) leaves the margin at its largest.
  const double margin =
      rival == -std::numeric_limits<double>::infinity() ? 1.0 : (at(index) - rival) / pairs;
  estimate.confidence = std::clamp(margin, 0.0, 1.0);
  return estimate;
}

}  // namespace divsnav::core
