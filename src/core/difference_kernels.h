#pragma once

#include <cstddef>
#include <cstdint>

#include "divsnav/core/simd_level.h"

namespace divsnav::core {

/// \brief The ground grid's footprints (GroundProfile), one entry per cell.
struct FootprintCells {
  const int* row;    ///< lower image row of the two (−1: outside the frame)
  const int* begin;  ///< first image column
  const int* end;    ///< one past the last image column
  std::size_t cells;
  std::size_t cells_per_row;  ///< cells of one grid row (the last row may have fewer), ≥ 1
};

/// \brief Scratch of the levels that sum footprints by prefix sums (internal). Image row v of
/// first_row + 1 … height − 1 has slot s = v − first_row − 1, and a span of columns
/// [span_begin[s], span_end[s]) that the caller sets: every footprint on rows v − 1 and v lies
/// within it, and a slot no footprint uses has an empty span (span_begin ≥ span_end). The
/// kernel computes the running sums of each slot with a span, over the span alone:
/// prefix[s · pitch + u] = Σ_{span_begin[s] ≤ c < u} (I[v−1][c] + I[v][c]) modulo 2¹⁶ for
/// span_begin[s] ≤ u ≤ span_end[s] (pitch ≥ width + 2). A footprint's sum is the difference of
/// two of them: the columns before the span, which the far rows' footprints never reach, are
/// not summed at all. row_last[r] is the last (lowest) image row a footprint of grid row r
/// (cells r · cells_per_row …) lies on, or anything ≤ first_row when none is inside; the
/// kernel makes a slot's sums once the grid rows before need them.
struct FootprintPrefix {
  std::uint16_t* prefix;
  const int* span_begin;
  const int* span_end;
  const int* row_last;
  std::size_t pitch;
  int first_row;
  int height;  ///< the frame's rows
};

/// \brief The per-pixel kernels of DivsStream and GroundProfile, one set per SimdLevel
/// (internal).
struct DifferenceKernels {
  /// d[i] = |current[i] − previous[i]|, then previous[i] = current[i], for i < n. The three
  /// ranges may not overlap.
  void (*difference)(const std::uint8_t* current, std::uint8_t* previous, std::uint8_t* d,
                     std::size_t n);
  /// counts[c] += the number of rows r < rows with d[r·width + c] > threshold, for c < width.
  /// No overflow check: the caller adds at most 65 535 rows.
  void (*count_above)(const std::uint8_t* d, std::size_t width, std::size_t rows,
                      std::uint8_t threshold, std::uint16_t* counts);
  /// Σ_{i<n} (above[i] + below[i]): a ground-grid cell's footprint on two image rows. Reads
  /// at most max(n, readable) bytes from each row; \a readable ≥ n is how many are there.
  std::uint32_t (*pair_sum)(const std::uint8_t* above, const std::uint8_t* below, std::size_t n,
                            std::size_t readable);
  /// The ground grid's cells as the means of their footprints (GroundProfile::sampleGrid()):
  /// for each cell i < cells, a footprint row[i] < 0 marks it outside (outside[i] = 1); a cell
  /// outside since the time zero keeps out[i]; any other gets out[i] = min(255, mean + ½)
  /// (float), mean = Σ of the two rows row[i] − 1, row[i] over columns begin[i] … end[i] − 1
  /// times reciprocal[2·(end[i] − begin[i])]. Every footprint row must be > scratch.first_row,
  /// and within its slot's span (the portable level does not use \a scratch).
  void (*footprint_means)(const FootprintCells& footprints, const FootprintPrefix& scratch,
                          const std::uint8_t* frame, std::ptrdiff_t stride_bytes, int width,
                          const float* reciprocal, std::uint8_t* outside, std::uint8_t* out);
};

/// \brief The kernels of \a level, which must be supported (simdLevelSupported()).
const DifferenceKernels& differenceKernels(SimdLevel level);

/// \brief Adds the n levels of \a d to eight interleaved sub-histograms (byte k of every
/// 8-byte word to sub[k]): the floor's fastest form (tools/divs-bench), read one word at a time
/// so that each pixel costs one counter increment and no load of its own. Scalar at every
/// level: a byte scatter gains nothing from vector units.
inline void histogramInto(const std::uint8_t* d, std::size_t n, std::uint32_t (*sub)[256]) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t word = 0;
    __builtin_memcpy(&word, d + i, 8);
    ++sub[0][word & 0xFF];
    ++sub[1][(word >> 8) & 0xFF];
    ++sub[2][(word >> 16) & 0xFF];
    ++sub[3][(word >> 24) & 0xFF];
    ++sub[4][(word >> 32) & 0xFF];
    ++sub[5][(word >> 40) & 0xFF];
    ++sub[6][(word >> 48) & 0xFF];
    ++sub[7][word >> 56];
  }
  for (; i < n; ++i) {
    ++sub[i & 7][d[i]];
  }
}

}  // namespace divsnav::core
