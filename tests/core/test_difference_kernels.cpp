// The per-pixel kernels at every SIMD level against plain scalar arithmetic, on every length
// around the vector widths (the tails of a vectorised loop are where levels could differ).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "difference_kernels.h"

namespace divsnav::core {
namespace {

class DifferenceKernelsAt : public testing::TestWithParam<SimdLevel> {};

TEST_P(DifferenceKernelsAt, EqualScalarArithmeticAtEveryLength) {
  const SimdLevel level = GetParam();
  if (!simdLevelSupported(level)) {
    GTEST_SKIP() << "this CPU has no " << toString(level);
  }
  const DifferenceKernels& kernels = differenceKernels(level);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t n = 0; n <= 300; ++n) {
    // GIVEN random frames (all levels, including 0 and 255) at an odd offset from alignment
    std::vector<std::uint8_t> current(n + 3);
    std::vector<std::uint8_t> previous(n + 3);
    for (std::size_t i = 0; i < n + 3; ++i) {
      current[i] = static_cast<std::uint8_t>(byte(rng));
      previous[i] = static_cast<std::uint8_t>(byte(rng));
    }
    const std::vector<std::uint8_t> before = previous;
    std::vector<std::uint8_t> d(n + 3, 0xAB);
    // WHEN differenced
    kernels.difference(current.data() + 3, previous.data() + 3, d.data() + 3, n);
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_EQ(d[i], 0xAB) << "wrote before the range";
      ASSERT_EQ(previous[i], before[i]) << "wrote before the range";
    }
    for (std::size_t i = 3; i < n + 3; ++i) {
      // THEN D = |a − b| and the previous frame became the current one
      ASSERT_EQ(d[i], std::abs(int{current[i]} - int{before[i]})) << n << " " << i;
      ASSERT_EQ(previous[i], current[i]) << n << " " << i;
    }
    // WHEN counted above every threshold (and on top of counts already there)
    for (const int threshold : {0, 1, 17, 128, 254, 255}) {
      std::vector<std::uint16_t> counts(n + 1, 0);
      for (std::size_t i = 0; i <= n; ++i) {
        counts[i] = static_cast<std::uint16_t>(i * 257);
      }
      kernels.count_above(d.data() + 3, n, 1, static_cast<std::uint8_t>(threshold), counts.data());
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(counts[i], static_cast<std::uint16_t>(i * 257 + (d[i + 3] > threshold ? 1 : 0)))
            << n << " " << i << " T=" << threshold;
      }
      ASSERT_EQ(counts[n], static_cast<std::uint16_t>(n * 257)) << "wrote past the range";
    }
  }
}

TEST_P(DifferenceKernelsAt, CountsAboveEqualScalarCountsOverManyRows) {
  const SimdLevel level = GetParam();
  if (!simdLevelSupported(level)) {
    GTEST_SKIP() << "this CPU has no " << toString(level);
  }
  const DifferenceKernels& kernels = differenceKernels(level);
  std::mt19937 rng(13);
  // Widths around the vectors and the 256-column blocks; row counts around the 255 rows an
  // 8-bit counter holds (a column above the threshold in every row is the worst case).
  for (const std::size_t width :
       {std::size_t{1}, std::size_t{31}, std::size_t{64}, std::size_t{255}, std::size_t{256},
        std::size_t{257}, std::size_t{640}}) {
    for (const std::size_t rows : {std::size_t{0}, std::size_t{1}, std::size_t{254},
                                   std::size_t{255}, std::size_t{256}, std::size_t{600}}) {
      // GIVEN D with every level, and some columns above any threshold below 255 in every row
      std::uniform_int_distribution<int> byte(0, 255);
      std::vector<std::uint8_t> d(width * rows);
      for (std::size_t i = 0; i < d.size(); ++i) {
        d[i] = (i % width) % 7 == 3 ? std::uint8_t{255} : static_cast<std::uint8_t>(byte(rng));
      }
      for (const int threshold : {0, 100, 254, 255}) {
        std::vector<std::uint16_t> counts(width + 1);
        std::vector<std::uint16_t> expected(width + 1);
        for (std::size_t c = 0; c <= width; ++c) {
          counts[c] = static_cast<std::uint16_t>(c * 31 + 5);
          expected[c] = counts[c];
        }
        for (std::size_t r = 0; r < rows; ++r) {
          for (std::size_t c = 0; c < width; ++c) {
            expected[c] =
                static_cast<std::uint16_t>(expected[c] + (d[r * width + c] > threshold ? 1 : 0));
          }
        }
        // WHEN counted
        kernels.count_above(d.data(), width, rows, static_cast<std::uint8_t>(threshold),
                            counts.data());
        // THEN every column's count is the scalar one, and nothing past the width changed
        ASSERT_EQ(counts, expected) << width << "x" << rows << " T=" << threshold;
      }
    }
  }
}

TEST_P(DifferenceKernelsAt, PairSumsEqualScalarSumsAtEveryLengthAndReadableSize) {
  const SimdLevel level = GetParam();
  if (!simdLevelSupported(level)) {
    GTEST_SKIP() << "this CPU has no " << toString(level);
  }
  const DifferenceKernels& kernels = differenceKernels(level);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t n = 0; n <= 100; ++n) {
    for (const std::size_t extra :
         {std::size_t{0}, std::size_t{1}, std::size_t{31}, std::size_t{32}, std::size_t{40}}) {
      // GIVEN two rows of exactly n + extra readable bytes (a vector holds exactly those, so
      // that a read past them is caught by ASan), the bytes after n must not be added
      std::vector<std::uint8_t> above(n + extra);
      std::vector<std::uint8_t> below(n + extra);
      std::uint32_t expected = 0;
      for (std::size_t i = 0; i < n + extra; ++i) {
        above[i] = static_cast<std::uint8_t>(byte(rng));
        below[i] = static_cast<std::uint8_t>(byte(rng));
        expected += i < n ? std::uint32_t{above[i]} + below[i] : 0U;
      }
      ASSERT_EQ(kernels.pair_sum(above.data(), below.data(), n, n + extra), expected)
          << n << " + " << extra;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Levels, DifferenceKernelsAt,
                         testing::Values(SimdLevel::kPortable, SimdLevel::kAvx2,
                                         SimdLevel::kAvx512),
                         [](const testing::TestParamInfo<SimdLevel>& param_info) {
                           return std::string(toString(param_info.param));
                         });

TEST(HistogramInto, CountsEveryLevelOnceAtEveryLength) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t n = 0; n <= 70; ++n) {
    std::vector<std::uint8_t> d(n);
    std::uint32_t expected[256] = {};
    for (auto& v : d) {
      v = static_cast<std::uint8_t>(byte(rng));
      ++expected[v];
    }
    alignas(64) std::uint32_t sub[8][256] = {};
    histogramInto(d.data(), n, sub);
    for (int v = 0; v < 256; ++v) {
      std::uint32_t sum = 0;
      for (const auto& h : sub) {
        sum += h[v];
      }
      ASSERT_EQ(sum, expected[v]) << n << " " << v;
    }
  }
}

}  // namespace
}  // namespace divsnav::core
