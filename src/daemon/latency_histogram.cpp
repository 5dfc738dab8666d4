#include "divsnav/daemon/latency_histogram.h"

#include <algorithm>
#include <cmath>

namespace divsnav::daemon {

void LatencyHistogram::add(std::int64_t duration_ns) {
  duration_ns = std::max<std::int64_t>(duration_ns, 0);
  const std::int64_t us = duration_ns / 1000;
  std::size_t index = 0;
  if (us < kFineLimit_us) {
    index = static_cast<std::size_t>(us);
  } else if (us < kCoarseLimit_us) {
    index = kFineBuckets + static_cast<std::size_t>((us - kFineLimit_us) / 1000);
  } else {
    index = buckets_.size() - 1;
  }
  ++buckets_[index];
  ++count_;
  max_ns_ = std::max(max_ns_, duration_ns);
}

double LatencyHistogram::percentile_us(double p) const {
  if (count_ == 0) {
    return 0.0;
  }
  const auto rank = static_cast<std::uint64_t>(
      std::ceil(std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < buckets_.size(); ++i) {
    seen += buckets_[i];
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      double upper_us = 0.0;
      if (i < kFineBuckets) {
        upper_us = static_cast<double>(i + 1);
      } else if (i + 1 < buckets_.size()) {
        upper_us =
            static_cast<double>(kFineLimit_us) + static_cast<double>(i - kFineBuckets + 1) * 1000.0;
      } else {
        upper_us = max_us();
      }
      return std::min(upper_us, max_us());
    }
  }
  return max_us();
}

void LatencyHistogram::clear() {
  buckets_.fill(0);
  count_ = 0;
  max_ns_ = 0;
}

}  // namespace divsnav::daemon
