#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "divsnav/core/control_law.h"
#include "divsnav/core/correspondence.h"
#include "divsnav/core/shift_estimator.h"
#include "divsnav/core/shift_selector.h"

namespace divsnav::core {
namespace {

std::vector<double> shiftVector(ShiftEstimator& estimator, const std::vector<float>& teach,
                                const std::vector<float>& replay) {
  std::vector<double> s(static_cast<std::size_t>(estimator.shiftVectorSize()));
  estimator.estimate(teach, replay, s);
  return s;
}

TEST(ShiftEstimator, HandComputedWincWithTwoBinWindows) {
  // GIVEN d = 4, e = 2; the replay is the teach vector moved one column to the right
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(4, 2).has_value());
  // teach windows u0 = [0 1] (+), u1 = [1 0] (−); replay windows r0 = [0 0] (flat, NCC 0),
  // r1 = [0 1] (+), r2 = [1 0] (−). With e = 2, Pearson is the sign of the two slopes' product.
  const auto s = shiftVector(estimator, {0, 1, 0, 0}, {0, 0, 1, 0});
  // THEN S[s = j − k]: S[−1] = c(1,0) = 0; S[0] = c(0,0) + c(1,1) = 0 − 1; S[1] = c(0,1) +
  // c(1,2) = 1 + 1; S[2] = c(0,2) = −1; s = −3, −2, 3 have no window pairs.
  const std::vector<double> expected = {0, 0, 0, -1, 2, -1, 0};
  ASSERT_EQ(s.size(), expected.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(s[i], expected[i], 1e-12) << "s = " << static_cast<int>(i) - 3;
  }
  EXPECT_EQ(estimator.pairCount(-3), 0);
  EXPECT_EQ(estimator.pairCount(-1), 1);
  EXPECT_EQ(estimator.pairCount(0), 2);
  EXPECT_EQ(estimator.pairCount(1), 2);
  EXPECT_EQ(estimator.pairCount(2), 1);
  EXPECT_EQ(estimator.pairCount(3), 0);
}

TEST(ShiftEstimator, HandComputedPearsonWithThreeBinWindows) {
  // GIVEN d = 4, e = 3: one teach window u = [1 2 4], replay windows [3 2 1] and [2 1 2]
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(4, 3).has_value());
  const auto s = shiftVector(estimator, {1, 2, 4, 9}, {3, 2, 1, 2});
  // u − ū = [−4 −1 5]/3. [3 2 1] − 2 = [1 0 −1]: r = −3 / √(42/9 · 2).
  // [2 1 2] − 5/3 = [1 −2 1]/3: r = (1/3) / √(42/9 · 6/9) = 3 / √252.
  EXPECT_NEAR(s[3], -3.0 / std::sqrt(42.0 / 9.0 * 2.0), 1e-12);
  EXPECT_NEAR(s[4], 3.0 / std::sqrt(252.0), 1e-12);
  EXPECT_EQ(s[2], 0.0);
  EXPECT_EQ(s[5], 0.0);
}

TEST(ShiftEstimator, FlatWindowsCorrelateWithNothing) {
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(10, 5).has_value());
  const std::vector<float> flat(10, 0.3F);
  const std::vector<float> textured = {0, 3, 1, 4, 1, 5, 9, 2, 6, 5};
  for (const double v : shiftVector(estimator, flat, textured)) {
    EXPECT_EQ(v, 0.0);
  }
  for (const double v : shiftVector(estimator, textured, std::vector<float>(10, 0.0F))) {
    EXPECT_EQ(v, 0.0);
  }
}

/// Change-vector levels from a seeded linear congruential generator: one of \a steps levels
/// \a step apart, the same sequence on every machine.
struct RandomLevels {
  std::uint32_t state;
  std::uint32_t steps = 200;
  float step = 0.25F;
  ChangeValue operator()() {
    state = state * 1664525U + 1013904223U;
    return static_cast<ChangeValue>((state >> 16) % steps) * step;
  }
};

// The original form of eq. 9: a Pearson dot product per window pair, in the order i = 0 … e−1.
std::vector<double> scalarShiftVector(const std::vector<ChangeValue>& teach,
                                      const std::vector<ChangeValue>& replay, int d, int e) {
  const auto normalized = [e](const std::vector<ChangeValue>& v, int k) {
    std::vector<double> y(static_cast<std::size_t>(e));
    double mean = 0.0;
    double energy = 0.0;
    for (int i = 0; i < e; ++i) {
      mean += static_cast<double>(v[static_cast<std::size_t>(k + i)]);
      energy += static_cast<double>(v[static_cast<std::size_t>(k + i)]) *
                static_cast<double>(v[static_cast<std::size_t>(k + i)]);
    }
    mean /= e;
    double variance = 0.0;
    for (int i = 0; i < e; ++i) {
      y[static_cast<std::size_t>(i)] =
          static_cast<double>(v[static_cast<std::size_t>(k + i)]) - mean;
      variance += y[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(i)];
    }
    if (variance <= 1e-12 * energy || variance == 0.0) {
      return std::vector<double>(static_cast<std::size_t>(e), 0.0);
    }
    const double inverse_norm = 1.0 / std::sqrt(variance);
    for (double& x : y) {
      x *= inverse_norm;
    }
    return y;
  };
  std::vector<double> s(static_cast<std::size_t>(2 * d - 1), 0.0);
  for (int k = 0; k < d - e; ++k) {
    const auto u = normalized(teach, k);
    for (int j = 0; j <= d - e; ++j) {
      const auto r = normalized(replay, j);
      double c = 0.0;
      for (int i = 0; i < e; ++i) {
        c += u[static_cast<std::size_t>(i)] * r[static_cast<std::size_t>(i)];
      }
      s[static_cast<std::size_t>(j - k + d - 1)] += c;
    }
  }
  return s;
}

TEST(ShiftEstimator, EverySimdLevelGivesTheScalarDotProductsBitForBit) {
  // GIVEN random change vectors (with flat stretches in both, and at d = 36 a large common
  // level under small changes, whose windows' means do not subtract exactly) of several sizes
  RandomLevels next{99};
  // (d − e + 1 replay windows: 60, 49, 29 with padding to the next 16; 32 and 2 with none and
  // almost all)
  for (const auto& [d, e] :
       {std::pair{64, 5}, std::pair{50, 2}, std::pair{37, 9}, std::pair{36, 5}, std::pair{3, 2}}) {
    std::vector<ChangeValue> teach(static_cast<std::size_t>(d));
    std::vector<ChangeValue> replay(static_cast<std::size_t>(d));
    const float common = d == 36 ? 4000.0F : 0.0F;
    for (int k = 0; k < d; ++k) {
      teach[static_cast<std::size_t>(k)] = common + (k % 13 < 3 ? 1.0F : next());
      replay[static_cast<std::size_t>(k)] = common + (k % 17 < 6 ? 2.0F : next());
    }
    const std::vector<double> expected = scalarShiftVector(teach, replay, d, e);
    for (const SimdLevel level : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
      ShiftEstimator estimator;
      ASSERT_FALSE(estimator.configure(d, e).has_value());
      if (!estimator.setSimdLevel(level)) {
        continue;  // this CPU has no such level
      }
      std::vector<double> shift(static_cast<std::size_t>(2 * d - 1), -1.0);
      // WHEN estimated in one step, and in two (the visual correspondence's way)
      estimator.estimate(teach, replay, shift);
      // THEN the shift vector is the scalar one, bit for bit
      ASSERT_EQ(std::memcmp(shift.data(), expected.data(), shift.size() * sizeof(double)), 0)
          << toString(level) << " d=" << d;
      estimator.setReplay(replay);
      std::fill(shift.begin(), shift.end(), -1.0);
      estimator.estimateAgainstReplay(teach, shift);
      ASSERT_EQ(std::memcmp(shift.data(), expected.data(), shift.size() * sizeof(double)), 0)
          << toString(level) << " d=" << d;
    }
  }
}

TEST(ShiftEstimator, CachedTeachWindowsGiveTheSameShiftVectorsAndAreEvictedByKey) {
  // GIVEN six random teach vectors, one replay vector and a cache of three slots
  constexpr int kBins = 50;
  constexpr int kWindow = 5;
  RandomLevels next{7, 300, 0.1F};
  std::vector<std::vector<ChangeValue>> teach(6, std::vector<ChangeValue>(kBins));
  std::vector<ChangeValue> replay(kBins);
  for (auto& vector : teach) {
    for (auto& v : vector) {
      v = next();
    }
  }
  for (auto& v : replay) {
    v = next();
  }
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(kBins, kWindow).has_value());
  estimator.configureTeachCache(3);
  estimator.setReplay(replay);
  std::vector<double> expected(static_cast<std::size_t>(estimator.shiftVectorSize()));
  std::vector<double> cached(expected.size());
  for (std::size_t key = 0; key < teach.size(); ++key) {
    EXPECT_FALSE(estimator.teachCached(key)) << key;
    estimator.cacheTeach(key, teach[key]);
    // THEN a cached teach vector gives estimateAgainstReplay()'s shift vector, bit for bit
    ASSERT_TRUE(estimator.teachCached(key));
    estimator.estimateAgainstReplay(teach[key], expected);
    estimator.estimateAgainstCachedTeach(key, cached);
    ASSERT_EQ(std::memcmp(cached.data(), expected.data(), cached.size() * sizeof(double)), 0)
        << key;
    // AND key k evicts key k − 3 (the same slot) only
    if (key >= 3) {
      EXPECT_FALSE(estimator.teachCached(key - 3)) << key;
    }
  }
  EXPECT_TRUE(estimator.teachCached(3));
  EXPECT_TRUE(estimator.teachCached(5));
  // AND clearing forgets every one
  estimator.clearTeachCache();
  for (std::size_t key = 0; key < teach.size(); ++key) {
    EXPECT_FALSE(estimator.teachCached(key)) << key;
  }
}

// \a estimator configured for d-bin vectors and e-bin windows at \a simd, with \a teach
// cached under key 1 and \a replay set, as the visual search prepares a screen. \return false
// when this CPU has no such level.
bool prepareScreen(ShiftEstimator& estimator, SimdLevel simd, int d, int e,
                   const std::vector<ChangeValue>& teach, const std::vector<ChangeValue>& replay) {
  EXPECT_FALSE(estimator.configure(d, e).has_value());
  if (!estimator.setSimdLevel(simd)) {
    return false;
  }
  estimator.configureTeachCache(2);
  estimator.cacheTeach(1, teach);
  estimator.setReplay(replay);
  return true;
}

TEST(ShiftEstimator, TheScreenIsWithinItsBoundOfTheExactPeakAtEveryLevel) {
  // GIVEN random change vectors (with flat stretches, and with a large common level under
  // small changes, whose normalised windows carry the rounding of the mean) of several sizes,
  // window lengths unrolled (3 … 8) and not (2, 9)
  RandomLevels next{5};
  int cases = 0;
  for (const auto& [d, e] : {std::pair{50, 5}, std::pair{64, 5}, std::pair{37, 9}, std::pair{36, 3},
                             std::pair{50, 8}, std::pair{3, 2}}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<ChangeValue> teach(static_cast<std::size_t>(d));
      std::vector<ChangeValue> replay(static_cast<std::size_t>(d));
      const float level = trial % 4 == 3 ? 4000.0F : 0.0F;
      for (int k = 0; k < d; ++k) {
        teach[static_cast<std::size_t>(k)] = level + (k % 11 < 2 ? 1.0F : next());
        replay[static_cast<std::size_t>(k)] =
            level +
            (trial % 2 == 0 ? teach[static_cast<std::size_t>((k + 3) % d)] - level : next());
      }
      for (const SimdLevel simd : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
        ShiftEstimator estimator;
        if (!prepareScreen(estimator, simd, d, e, teach, replay)) {
          continue;  // this CPU has no such level
        }
        // WHEN screened, and computed exactly
        const double screened = estimator.screenAgainstCachedTeach(1);
        std::vector<double> exact(static_cast<std::size_t>(estimator.shiftVectorSize()));
        estimator.estimateAgainstCachedTeach(1, exact);
        const double peak = *std::max_element(exact.begin(), exact.end());
        // THEN the screened peak is the exact one within the stated bound
        ASSERT_LE(std::abs(screened - peak), estimator.screenErrorBound())
            << toString(simd) << " d=" << d << " e=" << e << " trial " << trial;
        ++cases;
      }
    }
  }
  EXPECT_GE(cases, 6 * 20);
  // AND the bound is small enough to rule most candidates out (peaks are sums of up to d − e
  // correlations in [−1, 1])
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(50, 5).has_value());
  EXPECT_LT(estimator.screenErrorBound(), 2e-4);
  EXPECT_GT(estimator.screenErrorBound(), 0.0);
}

TEST(ShiftEstimator, AScreenWithACutoffIsTheFullScreenAtOrAboveItAndBelowItOtherwise) {
  // GIVEN teach vectors against replays that are one of them shifted by 2 (high peaks near lag
  // 0, which most lags cannot reach) or unrelated (low peaks), of several sizes
  RandomLevels next{11};
  int kept = 0;
  int cut = 0;
  int cut_short = 0;
  for (const auto& [d, e] :
       {std::pair{50, 5}, std::pair{64, 5}, std::pair{37, 9}, std::pair{36, 3}}) {
    for (int trial = 0; trial < 12; ++trial) {
      std::vector<ChangeValue> teach(static_cast<std::size_t>(d));
      std::vector<ChangeValue> replay(static_cast<std::size_t>(d));
      for (int k = 0; k < d; ++k) {
        teach[static_cast<std::size_t>(k)] = next();
      }
      for (int k = 0; k < d; ++k) {
        replay[static_cast<std::size_t>(k)] =
            trial % 3 != 2 ? teach[static_cast<std::size_t>((k + 2) % d)] : next();
      }
      for (const SimdLevel simd : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
        ShiftEstimator estimator;
        if (!prepareScreen(estimator, simd, d, e, teach, replay)) {
          continue;  // this CPU has no such level
        }
        const double full = estimator.screenAgainstCachedTeach(1);
        const double bound = estimator.screenErrorBound();
        // WHEN screened again with cutoffs below, at and above the full screen
        for (const double cutoff :
             {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
              0.0, 0.5 * full, full - 1.0, full - bound, full, std::nextafter(full, 1e9),
              full + bound, full + 0.5, full + 3.0, 2.0 * full + 10.0}) {
          const double screened = estimator.screenAgainstCachedTeach(1, cutoff);
          // THEN a full screen at or above the cutoff comes back bit for bit, and any other
          // below the cutoff
          if (!(full < cutoff)) {
            ASSERT_EQ(screened, full)
                << toString(simd) << " d=" << d << " trial " << trial << " cutoff " << cutoff;
            ++kept;
          } else {
            ASSERT_LT(screened, cutoff)
                << toString(simd) << " d=" << d << " trial " << trial << " cutoff " << cutoff;
            ++cut;
            cut_short += screened < full ? 1 : 0;
          }
        }
      }
    }
  }
  EXPECT_GT(kept, 100);
  EXPECT_GT(cut, 100);
  // AND the cutoff did skip work: many screens below it stopped short of the full value
  EXPECT_GT(cut_short, cut / 4);
}

TEST(ShiftEstimator, RejectsImpossibleWindows) {
  ShiftEstimator estimator;
  EXPECT_TRUE(estimator.configure(5, 5).has_value());
  EXPECT_TRUE(estimator.configure(5, 1).has_value());
}

TEST(ShiftSelector, ArgmaxTakesTheFirstMaximum) {
  ShiftSelector selector(ShiftSelection::kArgmax);
  const std::vector<double> s = {0, 1, 3, 2, 3, 0, 0};
  const std::vector<int> n = {1, 1, 1, 1, 1, 1, 1};
  EXPECT_EQ(selector.select(s, n).shift_columns, -1);  // index 2 of 7: s = 2 − 3
  EXPECT_EQ(selector.select(s, n).shift_columns, -1);  // argmax has no memory
}

TEST(ShiftSelector, HillClimbStartsAtArgmaxThenFollowsTheLocalPeak) {
  ShiftSelector selector(ShiftSelection::kHillClimb);
  const std::vector<int> n(9, 4);
  // GIVEN a first vector whose global peak is at s = +2 (index 6)
  EXPECT_EQ(selector.select(std::vector<double>{0, 0, 0, 1, 2, 3, 4, 3, 0}, n).shift_columns, 2);
  // WHEN the next vector has a higher peak far away (s = −3) and a lower local peak at s = +1
  // THEN hill climbing from s = +2 moves down-hill-free to the local peak s = +1, not to −3
  EXPECT_EQ(selector.select(std::vector<double>{0, 9, 0, 0, 1, 2, 1, 0, 0}, n).shift_columns, 1);
  // WHEN a time zero is declared THEN the next selection is the argmax again
  selector.reset();
  EXPECT_EQ(selector.select(std::vector<double>{0, 9, 0, 0, 1, 2, 1, 0, 0}, n).shift_columns, -3);
}

TEST(ShiftSelector, HillClimbStopsOnPlateausAndBreaksTiesTowardTheGlobalPeak) {
  ShiftSelector selector(ShiftSelection::kHillClimb);
  const std::vector<int> n(7, 1);
  EXPECT_EQ(selector.select(std::vector<double>{0, 0, 0, 5, 0, 0, 0}, n).shift_columns, 0);
  // a plateau: neighbours equal, not strictly higher → stay
  EXPECT_EQ(selector.select(std::vector<double>{1, 1, 1, 1, 1, 1, 2}, n).shift_columns, 0);
  // both neighbours higher and equal → toward the global maximum (index 0)
  EXPECT_EQ(selector.select(std::vector<double>{9, 0, 2, 1, 2, 0, 0}, n).shift_columns, -1);
}

TEST(ShiftSelector, ConfidenceIsPeakMarginPerWindowPair) {
  ShiftSelector selector(ShiftSelection::kArgmax);
  // GIVEN a peak of 10 at index 3 summed from 20 pairs, best rival (|Δ| > 2) 4 at index 0
  const std::vector<double> s = {4, 1, 9, 10, 9, 1, 2};
  const std::vector<int> n = {5, 10, 15, 20, 15, 10, 5};
  // THEN confidence = (10 − 4) / 20 (the near shoulders at ±1, ±2 are not rivals)
  EXPECT_DOUBLE_EQ(selector.select(s, n).confidence, 0.3);
  // a flat vector has no confidence
  EXPECT_DOUBLE_EQ(selector.select(std::vector<double>(7, 1.0), n).confidence, 0.0);
}

TEST(ShiftSelector, AFlatShiftVectorIsNoEstimate) {
  // GIVEN the pair counts of d = 50, e = 5 and the shift vector of two flat change vectors (a
  // frozen camera, a lens cap, darkness: every window has zero variance, so S = 0)
  ShiftEstimator estimator;
  ASSERT_FALSE(estimator.configure(50, 5).has_value());
  std::vector<int> n(static_cast<std::size_t>(estimator.shiftVectorSize()));
  for (int i = 0; i < estimator.shiftVectorSize(); ++i) {
    n[static_cast<std::size_t>(i)] = estimator.pairCount(i - 49);
  }
  const auto zero =
      shiftVector(estimator, std::vector<float>(50, 0.0F), std::vector<float>(50, 0.0F));
  for (const ShiftSelection mode : {ShiftSelection::kArgmax, ShiftSelection::kHillClimb}) {
    ShiftSelector selector(mode);
    // WHEN a shift is selected THEN there is none: not s = −(d − 1), the first entry
    const ShiftEstimate flat = selector.select(zero, n);
    EXPECT_FALSE(flat.valid);
    EXPECT_EQ(flat.shift_columns, 0);
    EXPECT_EQ(flat.confidence, 0.0);
    // AND a vector whose reachable entries are all equal, or all at or below zero mean
    // correlation, is none either
    EXPECT_FALSE(selector.select(std::vector<double>(zero.size(), 0.25), n).valid);
    std::array<double, 99> negative{};
    negative.fill(-1.0);
    negative[49] = 0.0;
    EXPECT_FALSE(selector.select(negative, n).valid);
  }
  // AND a flat vector between two real ones leaves the hill climb where it was
  ShiftSelector selector(ShiftSelection::kHillClimb);
  ASSERT_EQ(zero.size(), 99U);
  std::array<double, 99> peaked{};
  peaked[49 + 3] = 5.0;
  peaked[49 - 10] = 9.0;
  std::array<double, 99> first{};
  first[49 + 3] = 5.0;
  ASSERT_EQ(selector.select(first, n).shift_columns, 3);
  EXPECT_FALSE(selector.select(zero, n).valid);
  EXPECT_EQ(selector.select(peaked, n).shift_columns, 3);  // climbs from s = 3, not from 0
}

TEST(ShiftSelector, NeverSelectsAShiftNoWindowPairProduces) {
  // GIVEN d = 4, e = 2 (s = −3, −2 and 3 have no window pairs; their S stays 0) and a shift
  // vector whose reachable entries are all negative but one less so
  const std::vector<int> n = {0, 0, 1, 2, 2, 1, 0};
  const std::vector<double> s = {0, 0, -0.5, -2, -1, 0.2, 0};
  // WHEN argmax or a hill climb starting next to the unreachable end selects
  ShiftSelector argmax(ShiftSelection::kArgmax);
  ShiftSelector climb(ShiftSelection::kHillClimb);
  ASSERT_TRUE(climb.select(std::vector<double>{0, 0, 0, 0, 0, 1, 0}, n).valid);  // s = +2
  const std::vector<double> later = {0, 0, 0.3, -2, -1, -0.4, 0};
  // THEN only reachable shifts come out: argmax s = +2, and the climb from s = +2 stays on
  // its local peak, never stepping up onto the unreachable s = +3
  EXPECT_EQ(argmax.select(s, n).shift_columns, 2);
  const ShiftEstimate climbed = climb.select(later, n);
  EXPECT_TRUE(climbed.valid);
  EXPECT_EQ(climbed.shift_columns, 2);  // −0.4: −1 to its left, nothing to its right
}

TEST(Correspondence, ByDistanceEq13WithMonotonicClamp) {
  const std::vector<double> time = {0, 1, 2, 3, 4};
  const std::vector<double> distance = {0.0, 0.5, 1.0, 1.5, 2.0};
  const TeachTrack teach{time, distance, {}};
  Correspondence c(CorrespondenceMode::kDistance);
  EXPECT_EQ(c.match(teach, {0, 0.0, 0.1}), 0U);
  EXPECT_EQ(c.match(teach, {1, 0.0, 0.8}), 2U);   // |1.0 − .8| < |0.5 − .8|
  EXPECT_EQ(c.match(teach, {2, 0.0, 0.6}), 2U);   // would be 1: the clamp keeps 2
  EXPECT_EQ(c.match(teach, {3, 0.0, 1.25}), 3U);  // a tie goes to the later frame
  EXPECT_EQ(c.match(teach, {4, 0.0, 9.0}), 4U);   // past the end: the last frame
  c.reset();
  EXPECT_EQ(c.match(teach, {0, 0.0, 0.6}), 1U);
}

TEST(Correspondence, ByTimeEq12AndByIndexEq11) {
  const std::vector<double> time = {0.0, 0.1, 0.2, 0.4, 0.8};
  const std::vector<double> distance = {0, 0, 0, 0, 0};
  const TeachTrack teach{time, distance, {}};
  Correspondence by_time(CorrespondenceMode::kTime);
  EXPECT_EQ(by_time.match(teach, {7, 0.33, 5.0}), 3U);
  EXPECT_EQ(by_time.match(teach, {8, 0.65, 5.0}), 4U);
  Correspondence by_index(CorrespondenceMode::kIndex);
  EXPECT_EQ(by_index.match(teach, {2, 9.0, 9.0}), 2U);
  EXPECT_EQ(by_index.match(teach, {1, 9.0, 9.0}), 2U);  // clamp
  EXPECT_EQ(by_index.match(teach, {17, 9.0, 9.0}), 4U);
}

TEST(Correspondence, ByIndexPairsSelectionIndicesNotVectorOrdinals) {
  // GIVEN teach vectors recorded at selection indices 25…27 and, after a turn reset the teach
  // stream, 60…61 (the selected frames between had no change vector)
  const std::vector<double> time(5, 0.0);
  const std::vector<double> distance(5, 0.0);
  const std::vector<std::uint32_t> selected = {25, 26, 27, 60, 61};
  const TeachTrack teach{time, distance, selected};
  Correspondence by_index(CorrespondenceMode::kIndex);
  // WHEN replay frames with selection indices 26, 40 and 61 are paired
  // THEN each goes to the teach vector nearest in selection index (eq. 11), never backwards
  EXPECT_EQ(by_index.match(teach, {26, 0.0, 0.0}), 1U);
  EXPECT_EQ(by_index.match(teach, {40, 0.0, 0.0}), 2U);
  EXPECT_EQ(by_index.match(teach, {61, 0.0, 0.0}), 4U);
  EXPECT_EQ(by_index.match(teach, {30, 0.0, 0.0}), 4U);  // the monotonic clamp
}

TEST(ControlLaw, Eq15And16ClipAtTheirLimits) {
  const DivsParams p;
  struct Case {
    int s;
    double theta_deg;
    double y_m;
  };
  for (const Case c :
       {Case{0, 0, 0}, Case{3, 3, 0.03}, Case{-7, -7, -0.07}, Case{10, 10, 0.10},
        Case{12, 10, 0.12}, Case{-49, -10, -0.49}, Case{50, 10, 0.5}, Case{-60, -10, -0.5}}) {
    const DriftEstimate d = driftFromShift(c.s, p);
    EXPECT_DOUBLE_EQ(d.delta_theta_deg, c.theta_deg) << c.s;
    EXPECT_NEAR(d.delta_y_m, c.y_m, 1e-15) << c.s;
  }
  DivsParams custom;
  custom.heading_gain_deg_per_column = 0.5;
  custom.heading_limit_deg = 2.0;
  custom.lateral_gain_m_per_column = 0.02;
  custom.lateral_limit_m = 0.1;
  const DriftEstimate d = driftFromShift(3, custom);
  EXPECT_DOUBLE_EQ(d.delta_theta_deg, 1.5);
  EXPECT_DOUBLE_EQ(d.delta_y_m, 0.06);
  EXPECT_DOUBLE_EQ(driftFromShift(-9, custom).delta_theta_deg, -2.0);
  EXPECT_DOUBLE_EQ(driftFromShift(-9, custom).delta_y_m, -0.1);
}

}  // namespace
}  // namespace divsnav::core
