#include "divsnav/core/otsu.h"

#include <algorithm>
#include <cfloat>
#include <cstdint>

namespace divsnav::core {
namespace {
constexpr double kEpsilon = static_cast<double>(FLT_EPSILON);  // OpenCV's guard, as a double
}  // namespace

// This follows OpenCV 4.6's getThreshVal_Otsu_8u step for step (same double arithmetic in
// the same order, same FLT_EPSILON guards, strict '>' so the first maximum wins): the method's
// binary images must equal cv::threshold(THRESH_OTSU) bit for bit, and Otsu's criterion has
// ties and near-ties where any reordering of the sums changes the chosen level.
std::uint8_t otsuThreshold(const Histogram256& histogram) {
  std::uint64_t total = 0;
  for (const auto count : histogram) {
    total += count;
  }
  if (total == 0) {
    return 0;
  }
  const double scale = 1.0 / static_cast<double>(total);
  double mu = 0.0;
  for (int i = 0; i < 256; ++i) {
    mu += i * static_cast<double>(histogram[static_cast<std::size_t>(i)]);
  }
  mu *= scale;

  double mu1 = 0.0;
  double q1 = 0.0;
  double max_sigma = 0.0;
  int max_level = 0;
  for (int i = 0; i < 256; ++i) {
    const double p_i = histogram[static_cast<std::size_t>(i)] * scale;
    mu1 *= q1;
    q1 += p_i;
    const double q2 = 1.0 - q1;
    // q1 never decreases (a sum of non-negative terms, rounded monotonically), so once q2 is
    // below the guard every later level is skipped too, and none can be chosen: the levels past
    // the histogram's last populated one (most of them, for the small levels a difference
    // image holds) cost nothing. The same level as OpenCV's loop, which runs them all.
    if (q2 < kEpsilon) {
      break;
    }
    if (std::min(q1, q2) < kEpsilon || std::max(q1, q2) > 1.0 - kEpsilon) {
      continue;
    }
    mu1 = (mu1 + i * p_i) / q1;
    const double mu2 = (mu - q1 * mu1) / q2;
    const double sigma = q1 * q2 * (mu1 - mu2) * (mu1 - mu2);
    if (sigma > max_sigma) {
      max_sigma = sigma;
      max_level = i;
    }
  }
  return static_cast<std::uint8_t>(max_level);
}

}  // namespace divsnav::core
