#include "divsnav/core/shift_selector.h"

#include <algorithm>
#include <cstdlib>

namespace divsnav::core {
namespace {

int argmax(std::span<const double> values) {
  int best = 0;
  for (int i = 1; i < static_cast<int>(values.size()); ++i) {
    if (values[static_cast<std::size_t>(i)] > values[static_cast<std::size_t>(best)]) {
      best = i;
    }
  }
  return best;
}

}  // namespace

ShiftEstimate ShiftSelector::select(std::span<const double> shift_vector,
                                    std::span<const int> pair_counts) {
  const int size = static_cast<int>(shift_vector.size());
  const int centre = (size - 1) / 2;
  const int global = argmax(shift_vector);
  int index = global;
  if (mode_ == ShiftSelection::kHillClimb && has_previous_) {
    index = std::clamp(previous_index_, 0, size - 1);
    const auto at = [&](int i) { return shift_vector[static_cast<std::size_t>(i)]; };
    for (;;) {
      const bool left_up = index > 0 && at(index - 1) > at(index);
      const bool right_up = index + 1 < size && at(index + 1) > at(index);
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

  double rival = -1e300;
  for (int i = 0; i < size; ++i) {
    if (std::abs(i - index) > 2 && pair_counts[static_cast<std::size_t>(i)] > 0) {
      rival = std::max(rival, shift_vector[static_cast<std::size_t>(i)]);
    }
  }
  ShiftEstimate estimate;
  estimate.shift_columns = index - centre;
  const int pairs = pair_counts[static_cast<std::size_t>(index)];
  if (pairs > 0) {
    const double margin = (shift_vector[static_cast<std::size_t>(index)] - rival) / pairs;
    estimate.confidence = std::clamp(margin, 0.0, 1.0);
  }
  return estimate;
}

}  // namespace divsnav::core
