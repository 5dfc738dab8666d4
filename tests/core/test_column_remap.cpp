#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>
#include <random>
#include <vector>

#include "divsnav/core/column_remap.h"

namespace divsnav::core {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 48;
constexpr std::ptrdiff_t kStride = kWidth + 13;  // rows not packed: the view's stride is used

std::vector<std::uint8_t> noiseFrame(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pixel(0, 255);
  std::vector<std::uint8_t> frame(static_cast<std::size_t>(kStride) * kHeight);
  for (auto& p : frame) {
    p = static_cast<std::uint8_t>(pixel(rng));
  }
  return frame;
}

// What the remap must equal: the per-pixel gather, black outside the frame.
std::vector<std::uint8_t> gathered(const std::vector<std::uint8_t>& frame,
                                   const std::vector<int>& source) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kWidth) * kHeight);
  for (int y = 0; y < kHeight; ++y) {
    for (int u = 0; u < kWidth; ++u) {
      const int s = source[static_cast<std::size_t>(u)];
      out[static_cast<std::size_t>(y * kWidth + u)] =
          s >= 0 && s < kWidth ? frame[static_cast<std::size_t>(y * kStride + s)] : 0;
    }
  }
  return out;
}

// A pinhole camera (60° field of view) turned by delta_rad: the stabilisation's map.
std::vector<int> yawMap(double delta_rad) {
  const double c = 0.5 * kWidth;
  const double focal = c / std::tan(std::numbers::pi / 6.0);
  std::vector<int> source(kWidth);
  for (int u = 0; u < kWidth; ++u) {
    const double angle = std::atan((u + 0.5 - c) / focal) + delta_rad;
    source[static_cast<std::size_t>(u)] = static_cast<int>(std::floor(c + focal * std::tan(angle)));
  }
  return source;
}

// Calls check(remap) with a remap of \a source at every SIMD level this CPU runs (the copies
// differ by level; the rows may not).
template <typename Check>
void atEveryLevel(const std::vector<int>& source, Check&& check) {
  for (const SimdLevel level : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    ColumnRemap remap;
    if (!remap.setSimdLevel(level)) {
      continue;
    }
    SCOPED_TRACE(toString(level));
    remap.configure(kWidth, kHeight);
    ASSERT_TRUE(remap.setMap(source));
    check(remap);
  }
}

void expectRemapIsTheGather(const std::vector<int>& source, std::uint32_t seed) {
  const std::vector<std::uint8_t> frame = noiseFrame(seed);
  const std::vector<std::uint8_t> expected = gathered(frame, source);
  atEveryLevel(source, [&](ColumnRemap& remap) {
    // The output buffer is reused: a level that wrote too little would show last time's bytes.
    (void)remap.apply(ImageView{frame.data(), kWidth, kHeight, kStride});
    const std::vector<std::uint8_t> other = noiseFrame(seed + 1);
    (void)remap.apply(ImageView{other.data(), kWidth, kHeight, kStride});
    const ImageView out = remap.apply(ImageView{frame.data(), kWidth, kHeight, kStride});
    ASSERT_TRUE(out.valid());
    ASSERT_EQ(out.stride_bytes, kWidth);
    const std::vector<std::uint8_t> got(out.data, out.data + expected.size());
    EXPECT_EQ(got, expected);
  });
}

// differenceRow() at every level against remapRow() and the scalar difference, on \a source.
void expectDifferenceRowIsRemapThenDifference(const std::vector<int>& source, std::uint32_t seed) {
  const std::vector<std::uint8_t> frame = noiseFrame(seed);
  const std::vector<std::uint8_t> before = noiseFrame(seed + 7);  // the previous frame's rows
  atEveryLevel(source, [&](const ColumnRemap& remap) {
    for (int y = 0; y < kHeight; ++y) {
      const std::uint8_t* in = frame.data() + static_cast<std::ptrdiff_t>(y) * kStride;
      std::vector<std::uint8_t> remapped(kWidth);
      remap.remapRow(in, remapped.data());
      std::vector<std::uint8_t> previous(before.begin() + y * kStride,
                                         before.begin() + y * kStride + kWidth);
      std::vector<std::uint8_t> expected_d(kWidth);
      for (int u = 0; u < kWidth; ++u) {
        const int a = remapped[static_cast<std::size_t>(u)];
        const int b = previous[static_cast<std::size_t>(u)];
        expected_d[static_cast<std::size_t>(u)] = static_cast<std::uint8_t>(std::abs(a - b));
      }
      std::vector<std::uint8_t> d(kWidth, 0xAB);
      remap.differenceRow(in, previous.data(), d.data());
      ASSERT_EQ(d, expected_d) << "row " << y;
      ASSERT_EQ(previous, remapped) << "row " << y;  // the previous row became the remapped one
    }
  });
}

TEST(ColumnRemap, TheIdentityIsOneCopiedRun) {
  std::vector<int> source(kWidth);
  for (int u = 0; u < kWidth; ++u) {
    source[static_cast<std::size_t>(u)] = u;
  }
  expectRemapIsTheGather(source, 1);
  ColumnRemap remap;
  remap.configure(kWidth, kHeight);
  ASSERT_TRUE(remap.setMap(source));
  EXPECT_EQ(remap.runCount(), 1);
}

TEST(ColumnRemap, ShiftsBlackenTheColumnsThatLeaveTheFrame) {
  for (const int shift : {-700, -37, -1, 1, 15, 16, 17, 333, 640}) {
    std::vector<int> source(kWidth);
    for (int u = 0; u < kWidth; ++u) {
      source[static_cast<std::size_t>(u)] = u + shift;
    }
    SCOPED_TRACE(shift);
    expectRemapIsTheGather(source, static_cast<std::uint32_t>(shift + 1000));
  }
}

TEST(ColumnRemap, YawMapsOfEveryTurnEqualThePixelGatherAndItsDifference) {
  for (const double deg : {0.0, 0.05, -0.3, 1.0, -2.5, 5.0, -12.0, 29.0, -45.0, 80.0}) {
    SCOPED_TRACE(deg);
    expectRemapIsTheGather(yawMap(deg * std::numbers::pi / 180.0),
                           static_cast<std::uint32_t>(deg * 100 + 5000));
    expectDifferenceRowIsRemapThenDifference(yawMap(deg * std::numbers::pi / 180.0),
                                             static_cast<std::uint32_t>(deg * 100 + 7000));
  }
}

TEST(ColumnRemap, SmallTurnsAreMostlyCopied) {
  // The point of the runs: at a 1° turn a few dozen runs cover the row, not 640 columns.
  ColumnRemap remap;
  remap.configure(kWidth, kHeight);
  ASSERT_TRUE(remap.setMap(yawMap(std::numbers::pi / 180.0)));
  EXPECT_LT(remap.runCount(), 40);
}

TEST(ColumnRemap, ArbitraryMapsEqualThePixelGather) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> column(-50, kWidth + 50);
  std::uniform_int_distribution<int> run(1, 40);
  for (int trial = 0; trial < 50; ++trial) {
    // Pieces of shifts, repeats and random columns, some out of the frame.
    std::vector<int> source(kWidth);
    int u = 0;
    while (u < kWidth) {
      const int start = column(rng);
      const int length = run(rng);
      const bool repeat = trial % 3 == 0;
      for (int i = 0; i < length && u < kWidth; ++i, ++u) {
        source[static_cast<std::size_t>(u)] = repeat ? start : start + i;
      }
    }
    SCOPED_TRACE(trial);
    expectRemapIsTheGather(source, static_cast<std::uint32_t>(trial));
  }
}

TEST(ColumnRemap, RunsOfEveryLengthEqualThePixelGather) {
  // Copied and black runs of every length from 1 to 70 (the vector copies' whole steps, the
  // overlapping last step and the short forms), each followed by a gathered column.
  for (int length = 1; length <= 70; ++length) {
    std::vector<int> source(kWidth);
    int u = 0;
    int piece = 0;
    while (u < kWidth) {
      const bool black = piece % 3 == 2;
      const int start = (piece * 37) % (kWidth - length);
      for (int i = 0; i < length && u < kWidth; ++i, ++u) {
        source[static_cast<std::size_t>(u)] = black ? -1 : start + i;
      }
      if (u < kWidth) {
        source[static_cast<std::size_t>(u++)] = (piece * 11) % kWidth;
      }
      ++piece;
    }
    SCOPED_TRACE(length);
    expectRemapIsTheGather(source, static_cast<std::uint32_t>(length + 300));
    expectDifferenceRowIsRemapThenDifference(source, static_cast<std::uint32_t>(length + 900));
  }
}

TEST(ColumnRemap, StartsAtTheDefaultLevelAndRefusesOnesThisCpuCannotRun) {
  ColumnRemap remap;
  EXPECT_EQ(remap.simdLevel(), defaultSimdLevel());
  for (const SimdLevel level : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    EXPECT_EQ(remap.setSimdLevel(level), simdLevelSupported(level));
  }
}

TEST(ColumnRemap, AMapOrFrameOfAnotherSizeIsRefused) {
  ColumnRemap remap;
  remap.configure(kWidth, kHeight);
  EXPECT_FALSE(remap.setMap(std::vector<int>(kWidth - 1, 0)));
  const std::vector<std::uint8_t> frame = noiseFrame(3);
  EXPECT_FALSE(remap.apply(ImageView{frame.data(), kWidth - 2, kHeight, kStride}).valid());
  EXPECT_FALSE(remap.apply(ImageView{}).valid());
}

}  // namespace
}  // namespace divsnav::core
