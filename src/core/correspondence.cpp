#include "divsnav/core/correspondence.h"

#include <cmath>

namespace divsnav::core {
namespace {

// Walks forward from \a start over a non-decreasing sequence to the entry closest to
// \a target (ties: the later entry). Entries before \a start are never considered.
template <typename T>
std::size_t closestFrom(std::span<const T> values, std::size_t start, double target) {
  std::size_t i = start;
  const auto at = [&](std::size_t j) { return static_cast<double>(values[j]); };
  while (i + 1 < values.size() && at(i + 1) <= target) {
    ++i;
  }
  if (i + 1 < values.size() && std::abs(at(i + 1) - target) <= std::abs(at(i) - target)) {
    ++i;
  }
  return i;
}

}  // namespace

std::size_t Correspondence::match(const TeachTrack& teach, const StepPosition& replay) {
  const std::size_t n = teach.size();
  if (n == 0) {
    return 0;
  }
  const std::size_t from = last_ < n ? last_ : n - 1;
  std::size_t found = 0;
  if (mode_ == CorrespondenceMode::kIndex) {  // eq. 11
    if (teach.selection_index.size() == n) {
      found = closestFrom(teach.selection_index, from, static_cast<double>(replay.index));
    } else {
      found = replay.index < n ? replay.index : n - 1;  // clamped to the route
    }
  } else if (mode_ == CorrespondenceMode::kTime) {
    found = closestFrom(teach.time_s, from, replay.time_s);  // eq. 12
  } else {
    found = closestFrom(teach.distance_m, from, replay.distance_m);  // eq. 13
  }
  if (found < from) {
    found = from;  // the monotonic clamp
  }
  last_ = found;
  return found;
}

}  // namespace divsnav::core
