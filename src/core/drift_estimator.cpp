#include "divsnav/core/drift_estimator.h"

#include <algorithm>
#include <limits>

#include "divsnav/core/change_vector_codec.h"

namespace divsnav::core {

std::span<const ChangeValue> TeachRoute::vector(std::size_t i,
                                                std::span<ChangeValue> scratch) const {
  const auto d = static_cast<std::size_t>(bins);
  if (!vectors.empty()) {
    return vectors.subspan(i * d, d);
  }
  decodeChangeVector(codes.subspan(i * d, d), scales[i], scratch.first(d));
  return scratch.first(d);
}

std::optional<std::string> DriftEstimator::configure(const DivsParams& params, int width,
                                                     int height) {
  if (auto error = stream_.configure(params, width, height)) {
    return error;
  }
  if (auto error = estimator_.configure(params.bins, params.correlation_window)) {
    return error;
  }
  params_ = params;
  correspondence_ = Correspondence(params.correspondence);
  selector_ = ShiftSelector(params.selection);
  shift_vector_.assign(static_cast<std::size_t>(estimator_.shiftVectorSize()), 0.0);
  candidate_vector_.assign(shift_vector_.size(), 0.0);
  visual_index_ = 0;
  // Every candidate of one search in its own slot: at most 2·visual_window + 1 of them.
  estimator_.configureTeachCache(params.correspondence == CorrespondenceMode::kVisual
                                     ? 2 * static_cast<std::size_t>(params.visual_window_vectors) +
                                           2
                                     : 0);
  screened_peaks_.assign(2 * static_cast<std::size_t>(params.visual_window_vectors) + 1, 0.0);
  cached_route_ = nullptr;
  pair_counts_.resize(shift_vector_.size());
  teach_scratch_.assign(static_cast<std::size_t>(params.bins), 0.0F);
  for (int i = 0; i < estimator_.shiftVectorSize(); ++i) {
    pair_counts_[static_cast<std::size_t>(i)] = estimator_.pairCount(i - (params.bins - 1));
  }
  return std::nullopt;
}

DriftResult DriftEstimator::step(const ImageView& frame, const StepPosition& position,
                                 const TeachRoute& route) {
  return step(frame, nullptr, position, route);
}

DriftResult DriftEstimator::step(const ImageView& frame, const ColumnRemap& remap,
                                 const StepPosition& position, const TeachRoute& route) {
  return step(frame, &remap, position, route);
}

DriftResult DriftEstimator::step(const ImageView& frame, const ColumnRemap* remap,
                                 const StepPosition& position, const TeachRoute& route) {
  DriftResult result;
  const bool remap_fits =
      remap == nullptr || (remap->width() == frame.width && remap->height() == frame.height);
  if (!stream_.accepts(frame) || !remap_fits) {
    // Refused and counted by the stream, which is unchanged.
    (void)(remap != nullptr ? stream_.push(frame, *remap) : stream_.push(frame));
    result.status = DriftStatus::kRefused;
    return result;
  }
  const bool ready = remap != nullptr ? stream_.push(frame, *remap) : stream_.push(frame);
  if (route.size() == 0 || route.bins != params_.bins) {
    return result;
  }
  if (params_.correspondence == CorrespondenceMode::kVisual) {
    // The expected position comes from the travelled distance, as eq. 13 gives it; it keeps
    // advancing through blind phases (time zeros), so the search window is where the robot is.
    const std::size_t expected = correspondence_.match(route.track, position);
    if (!ready) {
      result.teach_index = std::max(visual_index_, std::min(expected, route.size() - 1));
      return result;
    }
    // The teach vector within ±visual_window of the expected one, never behind the last
    // match, whose shift vector peaks highest against the replay vector.
    const auto window = static_cast<std::size_t>(params_.visual_window_vectors);
    const std::size_t first = std::min(
        std::max(visual_index_, expected > window ? expected - window : 0), route.size() - 1);
    // At most visual_window past the expected vector: a match that ran ahead waits there for
    // the distance to catch up instead of pulling its own window further ahead every step.
    const std::size_t last = std::min(route.size() - 1, std::max(first, expected + window));
    double best_peak = 0.0;
    estimator_.setReplay(stream_.changeVector());  // one replay vector, many teach vectors
    const void* route_data = !route.vectors.empty() ? static_cast<const void*>(route.vectors.data())
                                                    : static_cast<const void*>(route.codes.data());
    if (route_data != cached_route_) {
      estimator_.clearTeachCache();
      cached_route_ = route_data;
    }
    // Screened first: each candidate's peak in float, within screenErrorBound() of its exact
    // peak. Only the candidates within twice that of the best screened peak can have the
    // largest exact peak (the exact best's screened peak is at most one bound below its exact
    // peak, which is at least the screened best's exact peak, itself at most one bound below
    // the screened best): those alone get the exact shift vector, in the route's order, and
    // the choice is the one the exact search of every candidate makes, bit for bit.
    //
    // The expected candidate is screened first, in full; each one after it with the cutoff of
    // the best screened so far, below which a candidate cannot contend (the final cutoff is
    // only higher): its lags with too few window pairs to reach the cutoff are skipped, and a
    // screen that comes back below the cutoff still tells the truth: it does not contend.
    const std::size_t pivot = std::clamp(expected, first, last);
    double best_screened = -std::numeric_limits<double>::infinity();
    const auto screen = [&](std::size_t i) {
      if (!estimator_.teachCached(i)) {
        estimator_.cacheTeach(i, route.vector(i, teach_scratch_));
      }
      const double screened = estimator_.screenAgainstCachedTeach(
          i, best_screened - 2.0 * estimator_.screenErrorBound());
      screened_peaks_[i - first] = screened;
      best_screened = std::max(best_screened, screened);
    };
    screen(pivot);
    for (std::size_t i = first; i <= last; ++i) {
      if (i != pivot) {
        screen(i);
      }
    }
    const double contender = best_screened - 2.0 * estimator_.screenErrorBound();
    bool chosen = false;
    for (std::size_t i = first; i <= last; ++i) {
      if (!(screened_peaks_[i - first] >= contender)) {
        continue;
      }
      estimator_.estimateAgainstCachedTeach(i, candidate_vector_);
      const double peak = *std::max_element(candidate_vector_.begin(), candidate_vector_.end());
      if (!chosen || peak > best_peak) {
        chosen = true;
        best_peak = peak;
        visual_index_ = i;
        shift_vector_.swap(candidate_vector_);
      }
    }
    result.teach_index = visual_index_;
  } else {
    // The correspondence advances with every frame, blind or not, so it tracks the route.
    result.teach_index = correspondence_.match(route.track, position);
    if (!ready) {
      return result;
    }
    estimator_.estimate(route.vector(result.teach_index, teach_scratch_), stream_.changeVector(),
                        shift_vector_);
  }
  // A frame identical to the previous one (a stalled camera, a blank view) says nothing about
  // where the robot is now: whatever the stream still holds is from before.
  result.shift = stream_.lastDifferenceEmpty() ? ShiftEstimate{}
                                               : selector_.select(shift_vector_, pair_counts_);
  if (!result.shift.valid) {
    result.status = DriftStatus::kNoEstimate;
    return result;
  }
  result.drift = driftFromShift(result.shift.shift_columns, params_);
  result.status = DriftStatus::kEstimate;
  return result;
}

void DriftEstimator::timeZero() {
  stream_.reset();
  selector_.reset();
}

void DriftEstimator::restart() {
  timeZero();
  correspondence_.reset();
  visual_index_ = 0;
  estimator_.clearTeachCache();  // the next replay's route may sit where this one did
}

}  // namespace divsnav::core
