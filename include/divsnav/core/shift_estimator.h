#pragma once

#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/simd_level.h"

namespace divsnav::core {

/// \brief WINC shift estimation between a teach and a replay change vector (eq. 9).
///
/// For each teach window start k = 0 … d−e−1 the window u = v_t[k … k+e−1] is correlated
/// (Pearson, 0 when either side has zero variance) with every replay window
/// v_r[j … j+e−1], j = 0 … d−e; the coefficient is added to S[s] for s = j − k. The shift
/// vector S has 2d−1 entries for s = −(d−1) … d−1, stored at index s + d − 1.
/// s > 0: the replay content sits s columns to the right of where it sat in the teach vector
/// (the robot is turned or displaced to the left of the teach path).
///
/// configure() allocates; estimate() is real-time safe. Not thread-safe.
class ShiftEstimator {
 public:
  /// \brief Replay windows are correlated this many at a time (two AVX-512 vectors).
  static constexpr int kCorrelationBlock = 16;

  /// \brief Prepares for vectors of \a bins values and windows of \a window values.
  [[nodiscard]] std::optional<std::string> configure(int bins, int window);

  /// \brief Computes the shift vector of \a teach against \a replay into \a shift_vector.
  /// \param[in] teach,replay change vectors of bins() values.
  /// \param[out] shift_vector 2·bins()−1 values, index s + bins() − 1.
  void estimate(std::span<const ChangeValue> teach, std::span<const ChangeValue> replay,
                std::span<double> shift_vector);

  /// \brief The same in two steps, for one replay vector against several teach vectors (visual
  /// correspondence): setReplay() normalises the replay windows once, estimateAgainstReplay()
  /// then gives exactly estimate(teach, replay, shift_vector) for each \a teach.
  void setReplay(std::span<const ChangeValue> replay);
  void estimateAgainstReplay(std::span<const ChangeValue> teach, std::span<double> shift_vector);

  /// \brief A cache of normalised teach windows for the visual search, whose candidates move
  /// by about one teach vector a frame: up to \a slots teach vectors, each under the caller's
  /// key (its index on the route), key k in slot k mod slots. Allocates; 0 slots: no cache.
  void configureTeachCache(std::size_t slots);
  /// \brief True when \a key's windows are in the cache.
  [[nodiscard]] bool teachCached(std::size_t key) const;
  /// \brief Normalises \a teach's windows into \a key's slot (evicting what was there).
  /// Needs a cache (configureTeachCache()). Real-time safe.
  void cacheTeach(std::size_t key, std::span<const ChangeValue> teach);
  /// \brief estimateAgainstReplay() for the teach vector cached under \a key (teachCached()),
  /// bit for bit: the windows are the ones it would normalise.
  void estimateAgainstCachedTeach(std::size_t key, std::span<double> shift_vector);
  /// \brief The visual search's screen: the largest entry of the shift vector
  /// estimateAgainstCachedTeach(\a key) would give, computed in float, within
  /// screenErrorBound() of it. Needs setReplay() after configureTeachCache(). Real-time safe.
  ///
  /// With a \a cutoff, lags whose few window pairs cannot screen as high as it are not
  /// computed: a screen ≥ \a cutoff is returned as without one, bit for bit; a lower one may
  /// come back lower still, but always below \a cutoff. (−∞, the default: every lag.)
  [[nodiscard]] double screenAgainstCachedTeach(
      std::size_t key, double cutoff = -std::numeric_limits<double>::infinity());
  /// \brief A rigorous bound on |screenAgainstCachedTeach(k) − max of the exact shift vector|
  /// (from the float rounding of every product and sum; ~1.4e-4 at d = 50, e = 5).
  [[nodiscard]] double screenErrorBound() const { return screen_error_bound_; }
  /// \brief Forgets every cached teach vector (another route, or a new replay). Real-time safe.
  void clearTeachCache();

  /// \brief Runs the correlations at \a level (widestSimdLevel() until called): the same
  /// shift vector at every level. \return false, and no change, when this CPU cannot run it.
  bool setSimdLevel(SimdLevel level);
  [[nodiscard]] SimdLevel simdLevel() const { return simd_level_; }

  /// \brief Number of (k, j) window pairs that contribute to S[s]; 0 for unreachable s.
  [[nodiscard]] int pairCount(int shift_columns) const;

  [[nodiscard]] int bins() const { return bins_; }
  [[nodiscard]] int window() const { return window_; }
  /// \brief Length of a shift vector, 2·bins()−1.
  [[nodiscard]] int shiftVectorSize() const { return 2 * bins_ - 1; }

 private:
  // Writes the zero-mean, unit-norm version of every window of \a vector into \a out
  // (count × window values; all zero where the window has no variance).
  void normalizeWindows(std::span<const ChangeValue> vector, int count, double* out) const;

  int bins_ = 0;
  int window_ = 0;
  SimdLevel simd_level_ = widestSimdLevel();
  std::vector<double> teach_windows_;   // (d − e) × e
  std::vector<double> replay_windows_;  // (d − e + 1) × e
  // The replay windows transposed, e × padded_count_: element i of every window j in a row, so
  // that one teach window meets all replay windows in vector operations over j. The rows are
  // padded with zero windows to a whole number of vector blocks: a zero window adds +0.0, which
  // changes no sum, so no window is left to a scalar tail.
  int padded_count_ = 0;
  std::vector<double> replay_by_element_;
  // The shift vector as correlate() sums it: index s + d − 1, with room for the padding's
  // (zero) entries past 2d − 1.
  std::vector<double> shift_sums_;
  // Correlates \a teach_windows ((d − e) × e, normalised) with the replay windows.
  void correlate(const double* teach_windows, std::span<double> shift_vector);
  // The teach window cache: slots × (d − e) × e values, and each slot's key (kNoKey: empty).
  static constexpr std::size_t kNoKey = static_cast<std::size_t>(-1);
  std::vector<double> cached_windows_;
  std::vector<std::size_t> cached_keys_;
  // The screen (visual search): the cached windows and the replay windows in float, the
  // replay's transposed into e rows of screen_stride_ with kCorrelationBlock zero windows on
  // either side (a block of shifts reaching past the first or last window reads zeros).
  std::vector<float> cached_screen_windows_;
  int screen_stride_ = 0;
  std::vector<float> screen_by_element_;
  // kCorrelationBlock copies of screen_by_element_, copy m its values shifted left by m, each
  // copy 64-byte aligned from alignedScreenCopies() on.
  std::vector<float> screen_copies_;
  float* alignedScreenCopies();
  int screen_copy_size_ = 0;  // values in each shifted copy (the rows and a block of zeros)
  double screen_error_bound_ = 0.0;
};

}  // namespace divsnav::core
