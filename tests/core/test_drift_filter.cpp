// The drift filter over (heading error ψ, lateral offset y): convergence from a known truth,
// outliers rejected both ways, odometry prediction, variance growth without measurements.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "divsnav/core/drift_filter.h"

namespace divsnav::core {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kLookahead_m = 2.5;

// A robot driving straight with a constant true heading error and its measurements, from the
// filter's own models with seeded Gaussian noise.
struct Truth {
  double psi_rad = 0.0;
  double y_m = 0.0;
  void drive(double ds_m) { y_m += ds_m * std::sin(psi_rad); }
  [[nodiscard]] double shift(const DriftFilterParams& p) const {
    return psi_rad + p.shift_lateral_rad_per_m * y_m;
  }
  [[nodiscard]] double ground() const { return y_m + kLookahead_m * psi_rad; }
};

TEST(DriftFilter, ConvergesToAKnownTruthFromShiftAndFloor) {
  // GIVEN a robot 6° to the left and 0.2 m to the right of the path, driving straight
  DriftFilter filter;
  const DriftFilterParams& p = filter.params();
  Truth truth{6.0 * kDeg, -0.2};
  std::mt19937 rng(7);
  std::normal_distribution<double> shift_noise(0.0, p.shift_std_rad / 0.5);
  std::normal_distribution<double> ground_noise(0.0, p.ground_std_m / 0.5);
  const double initial_heading_std = filter.headingStd_rad();
  const double initial_lateral_std = filter.lateralStd_m();
  // WHEN it drives 3 m with a shift and a floor reading (confidence 0.5) every 1.5 cm
  for (int k = 0; k < 200; ++k) {
    truth.drive(0.015);
    filter.predict(0.015, 0.0);
    (void)filter.updateShift(truth.shift(p) + shift_noise(rng), 0.0, 0.5);
    (void)filter.updateGround(truth.ground() + ground_noise(rng), kLookahead_m, 0.0, 0.5);
  }
  // THEN the state is the truth within a fraction of a degree and a centimetre or two, and the
  // filter is much more certain than it began
  EXPECT_NEAR(filter.heading_rad(), truth.psi_rad, 0.5 * kDeg);
  EXPECT_NEAR(filter.lateral_m(), truth.y_m, 0.02);
  EXPECT_LT(filter.headingStd_rad(), 0.1 * initial_heading_std);
  EXPECT_LT(filter.lateralStd_m(), 0.1 * initial_lateral_std);
  // AND honest: the errors are within three of its standard deviations
  EXPECT_LT(std::abs(filter.heading_rad() - truth.psi_rad), 3.0 * filter.headingStd_rad());
  EXPECT_LT(std::abs(filter.lateral_m() - truth.y_m), 3.0 * filter.lateralStd_m());
  // (a 3σ gate rejects about 0.3 % of honest readings)
  EXPECT_LE(filter.rejected(), 4U);
  EXPECT_EQ(filter.accepted() + filter.rejected(), 400U);
}

TEST(DriftFilter, ShiftAloneObservesTheLateralOffsetThroughMotion) {
  // GIVEN only shift readings (no floor) of a robot with a heading error and an offset
  DriftFilter filter;
  const DriftFilterParams& p = filter.params();
  Truth truth{-4.0 * kDeg, 0.1};
  // WHEN it drives 5 m: y moves by ds·sin ψ, which the prediction ties to ψ
  for (int k = 0; k < 330; ++k) {
    truth.drive(0.015);
    filter.predict(0.015, 0.0);
    (void)filter.updateShift(truth.shift(p), 0.0, 1.0);
  }
  // THEN the heading is found (the lateral offset only where the shift's k·y separates it)
  EXPECT_NEAR(filter.heading_rad(), truth.psi_rad, 1.0 * kDeg);
  EXPECT_NEAR(filter.lateral_m(), truth.y_m, 0.05);
}

// A filter converged on ψ = 0, y = 0 by consistent readings.
DriftFilter converged() {
  DriftFilter filter;
  for (int k = 0; k < 100; ++k) {
    filter.predict(0.015, 0.0);
    (void)filter.updateShift(0.0, 0.0, 0.8);
    (void)filter.updateGround(0.0, kLookahead_m, 0.0, 0.8);
  }
  return filter;
}

TEST(DriftFilter, AConfidentWrongShiftIsOutvotedByTheFloor) {
  // GIVEN a filter that the shift and the floor agree on
  DriftFilter filter = converged();
  const std::uint32_t rejected = filter.rejected();
  // WHEN the shift says 8° with full confidence while the floor keeps reading 0
  for (int k = 0; k < 20; ++k) {
    filter.predict(0.015, 0.0);
    EXPECT_EQ(filter.updateShift(8.0 * kDeg, 0.0, 1.0), FilterVerdict::kRejected) << k;
    EXPECT_GT(filter.lastMahalanobis2(), 9.0);
    EXPECT_EQ(filter.updateGround(0.0, kLookahead_m, 0.0, 0.8), FilterVerdict::kAccepted) << k;
  }
  // THEN every wrong shift is rejected and the state has not moved
  EXPECT_EQ(filter.rejected(), rejected + 20U);
  EXPECT_NEAR(filter.heading_rad(), 0.0, 0.1 * kDeg);
  EXPECT_NEAR(filter.lateral_m(), 0.0, 0.005);
}

TEST(DriftFilter, AConfidentWrongFloorIsOutvotedByTheShift) {
  // GIVEN a filter that the shift and the floor agree on
  DriftFilter filter = converged();
  // WHEN the floor reads 0.3 m (a wrong match) with full confidence while the shift reads 0
  for (int k = 0; k < 20; ++k) {
    filter.predict(0.015, 0.0);
    EXPECT_EQ(filter.updateGround(0.3, kLookahead_m, 0.0, 1.0), FilterVerdict::kRejected) << k;
    EXPECT_EQ(filter.updateShift(0.0, 0.0, 0.8), FilterVerdict::kAccepted) << k;
  }
  // THEN the state has not moved
  EXPECT_NEAR(filter.heading_rad(), 0.0, 0.1 * kDeg);
  EXPECT_NEAR(filter.lateral_m(), 0.0, 0.005);
}

TEST(DriftFilter, WrongFirstShiftsAreOvercomeByTheFloorAndLaterShifts) {
  // GIVEN a robot on the taught heading 0.25 m right of the path (issue 13's seed 3 corridor
  // case) whose first shift readings are confidently wrong (+6°)
  DriftFilter filter;
  const DriftFilterParams& p = filter.params();
  Truth truth{0.0, -0.25};
  for (int k = 0; k < 5; ++k) {
    filter.predict(0.015, 0.0);
    (void)filter.updateShift(6.0 * kDeg, 0.0, 1.0);
  }
  ASSERT_GT(filter.heading_rad(), 3.0 * kDeg);  // the wrong shifts were believed at first
  // WHEN the floor reads the offset correctly and the shift comes right
  bool ground_rejected_first = false;
  for (int k = 0; k < 200; ++k) {
    filter.predict(0.015, 0.0);
    const FilterVerdict ground = filter.updateGround(truth.ground(), kLookahead_m, 0.0, 0.6);
    ground_rejected_first = ground_rejected_first || (k == 0 && ground == FilterVerdict::kRejected);
    (void)filter.updateShift(truth.shift(p), 0.0, 1.0);
  }
  // THEN the confident wrong state rejected them at first, then gave way (its covariance reset
  // after the rejections in a row) and the state has the offset
  EXPECT_TRUE(ground_rejected_first);
  EXPECT_GE(filter.covarianceResets(), 1U);
  EXPECT_NEAR(filter.lateral_m(), truth.y_m, 0.02);
  EXPECT_NEAR(filter.heading_rad(), 0.0, 0.5 * kDeg);
}

TEST(DriftFilter, ReferenceHeadingsAreReadRelativeToTheCurrentOne) {
  // GIVEN a filter at ψ = 0 that reads a shift of −3° taken in a reference heading 3° right of
  // the current one: that is the current heading exactly
  DriftFilter filter = converged();
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(filter.updateShift(-3.0 * kDeg, -3.0 * kDeg, 1.0), FilterVerdict::kAccepted);
    // and a floor read in that reference sees X_g·(−3°)
    EXPECT_EQ(filter.updateGround(kLookahead_m * -3.0 * kDeg, kLookahead_m, -3.0 * kDeg, 1.0),
              FilterVerdict::kAccepted);
  }
  EXPECT_NEAR(filter.heading_rad(), 0.0, 0.05 * kDeg);
  EXPECT_NEAR(filter.lateral_m(), 0.0, 0.002);
}

TEST(DriftFilter, PredictionFollowsOdometry) {
  // GIVEN a filter at ψ = 0, y = 0
  DriftFilter filter;
  // WHEN the odometry heading turns 0.1 rad left over 1 m in one step
  filter.predict(1.0, 0.1);
  // THEN ψ is 0.1 and y is the arc at the mean heading
  EXPECT_NEAR(filter.heading_rad(), 0.1, 1e-12);
  EXPECT_NEAR(filter.lateral_m(), std::sin(0.05), 1e-12);
  // WHEN it drives 2 m more at that heading in 100 steps
  for (int k = 0; k < 100; ++k) {
    filter.predict(0.02, 0.0);
  }
  // THEN y grows by 2·sin(0.1)
  EXPECT_NEAR(filter.lateral_m(), std::sin(0.05) + 2.0 * std::sin(0.1), 1e-9);
  // AND a negative distance is no motion
  const double y = filter.lateral_m();
  filter.predict(-1.0, 0.0);
  EXPECT_DOUBLE_EQ(filter.lateral_m(), y);
}

TEST(DriftFilter, VarianceGrowsWithoutMeasurements) {
  // GIVEN a filter that knows its state well, ψ and y uncorrelated (a converged filter's
  // correlation can make y's variance shrink first: the floor pins y + X_g·ψ, which driving
  // forward by X_g turns into y itself)
  DriftFilterParams p;
  p.initial_heading_std_rad = 0.5 * kDeg;
  p.initial_lateral_std_m = 0.01;
  DriftFilter filter;
  filter.reset(p);
  double heading_std = filter.headingStd_rad();
  double lateral_std = filter.lateralStd_m();
  double last_step = 0.0;
  // WHEN it drives 5 m without a measurement
  for (int k = 0; k < 50; ++k) {
    filter.predict(0.1, 0.0);
    // THEN both standard deviations grow every step, the lateral one ever faster (the heading
    // uncertainty integrates into it)
    EXPECT_GT(filter.headingStd_rad(), heading_std);
    EXPECT_GT(filter.lateralStd_m(), lateral_std);
    const double step = filter.lateralStd_m() - lateral_std;
    if (k > 10) {
      EXPECT_GT(step, last_step);
    }
    last_step = step;
    heading_std = filter.headingStd_rad();
    lateral_std = filter.lateralStd_m();
  }
  // AND the heading's variance grew by exactly its process noise
  const double q = p.heading_process_std_rad;
  EXPECT_NEAR(filter.headingStd_rad() * filter.headingStd_rad(),
              p.initial_heading_std_rad * p.initial_heading_std_rad + q * q * 5.0, 1e-12);
}

TEST(DriftFilter, LowConfidenceWeighsLess) {
  // GIVEN two fresh filters WHEN each reads the same shift, at confidence 1 and at 0.1
  DriftFilter sure;
  DriftFilter unsure;
  (void)sure.updateShift(5.0 * kDeg, 0.0, 1.0);
  (void)unsure.updateShift(5.0 * kDeg, 0.0, 0.1);
  // THEN the confident reading moves the state further and leaves it more certain
  EXPECT_GT(sure.heading_rad(), unsure.heading_rad());
  EXPECT_GT(unsure.heading_rad(), 0.0);
  EXPECT_LT(sure.headingStd_rad(), unsure.headingStd_rad());
}

TEST(DriftFilter, RejectionsInARowResetTheCovariance) {
  // GIVEN a filter converged on ψ = 0
  DriftFilter filter = converged();
  const int n = filter.params().reset_after_rejections;
  // WHEN only readings of 10° come, n of them in a row
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(filter.updateShift(10.0 * kDeg, 0.0, 1.0), FilterVerdict::kRejected);
  }
  // THEN the covariance is back to the initial one and the next reading is accepted
  EXPECT_EQ(filter.covarianceResets(), 1U);
  EXPECT_NEAR(filter.headingStd_rad(), filter.params().initial_heading_std_rad, 1e-9);
  EXPECT_EQ(filter.updateShift(10.0 * kDeg, 0.0, 1.0), FilterVerdict::kAccepted);
  EXPECT_GT(filter.heading_rad(), 5.0 * kDeg);
}

TEST(DriftFilter, IsDeterministic) {
  // GIVEN two filters fed the same readings THEN their states are identical bit for bit
  DriftFilter a;
  DriftFilter b;
  for (int k = 0; k < 50; ++k) {
    for (DriftFilter* f : {&a, &b}) {
      f->predict(0.015, 0.001 * k);
      (void)f->updateShift(0.01 * std::sin(k), 0.002, 0.3);
      (void)f->updateGround(0.05 * std::cos(k), kLookahead_m, -0.001, 0.4);
    }
  }
  EXPECT_EQ(a.heading_rad(), b.heading_rad());
  EXPECT_EQ(a.lateral_m(), b.lateral_m());
  EXPECT_EQ(a.covariance(), b.covariance());
}

// A filter with the bias state: the odometry's heading-drift rate b.
DriftFilterParams withBias() {
  DriftFilterParams p;
  p.initial_bias_std_rad_per_m = 1.0 * kDeg;
  p.bias_process_std_rad_per_m = 0.01 * kDeg;
  return p;
}

TEST(DriftFilter, LearnsTheOdometrysHeadingDriftAndCarriesItWhenReadingsStop) {
  // GIVEN a robot whose unequal wheels turn it 1.43°/m left (a 1 % radius difference on a
  // 0.4 m track) while odometry reports a straight line, and two filters, one with the bias
  // state and one without
  constexpr double kBias = 0.025;  // rad/m, the truth
  DriftFilter biased;
  biased.reset(withBias());
  DriftFilter plain;
  const DriftFilterParams& p = biased.params();
  Truth truth{0.0, 0.0};
  std::mt19937 rng(11);
  std::normal_distribution<double> shift_noise(0.0, p.shift_std_rad / 0.5);
  std::normal_distribution<double> ground_noise(0.0, p.ground_std_m / 0.5);
  // WHEN it drives 9 m with a shift and a floor reading every 1.5 cm, steered back now and
  // then (odometry sees the correction turns: ψ drops by them in truth and filters alike)
  for (int k = 0; k < 600; ++k) {
    double turn = 0.0;
    if (k % 40 == 39) {
      turn = -biased.heading_rad();
    }
    truth.psi_rad += turn + kBias * 0.015;
    truth.drive(0.015);
    for (DriftFilter* f : {&biased, &plain}) {
      f->predict(0.015, turn);
      const double shift = truth.shift(p) + shift_noise(rng);
      const double ground = truth.ground() + ground_noise(rng);
      (void)f->updateShift(shift, 0.0, 0.5);
      (void)f->updateGround(ground, kLookahead_m, 0.0, 0.5);
    }
  }
  // THEN the bias state holds the drift rate within a fifth of it (the heading's random walk
  // explains part of the drift), and is much more certain of it than at the start
  EXPECT_NEAR(biased.bias_rad_per_m(), kBias, kBias / 5.0);
  EXPECT_LT(biased.biasStd_rad_per_m(), 0.5 * p.initial_bias_std_rad_per_m);
  EXPECT_EQ(plain.bias_rad_per_m(), 0.0);
  // WHEN the readings stop (a blind bend) for 3 m
  for (int k = 0; k < 200; ++k) {
    truth.psi_rad += kBias * 0.015;
    truth.drive(0.015);
    biased.predict(0.015, 0.0);
    plain.predict(0.015, 0.0);
  }
  // THEN the filter with the bias state has carried the heading with it (the truth turned
  // 4.3° more), the one without has not
  EXPECT_NEAR(biased.heading_rad(), truth.psi_rad, 1.0 * kDeg);
  EXPECT_GT(std::abs(plain.heading_rad() - truth.psi_rad), 3.0 * kDeg);
  EXPECT_LT(std::abs(biased.lateral_m() - truth.y_m), std::abs(plain.lateral_m() - truth.y_m));
  // AND honest about it: the error within three of its standard deviations
  EXPECT_LT(std::abs(biased.heading_rad() - truth.psi_rad), 3.0 * biased.headingStd_rad());
}

TEST(DriftFilter, WithoutBiasLearningAReadingLeavesTheDriftRateAlone) {
  // GIVEN a filter with the bias state that has driven 1 m
  DriftFilter filter;
  filter.reset(withBias());
  filter.predict(1.0, 0.0);
  const double bias = filter.bias_rad_per_m();
  const double bias_std = filter.biasStd_rad_per_m();
  // WHEN bias learning is off (a bend) and a reading says the heading is 3° left
  filter.setBiasLearning(false);
  EXPECT_EQ(filter.updateShift(3.0 * kDeg, 0.0, 1.0), FilterVerdict::kAccepted);
  // THEN ψ moved, b and its variance did not
  EXPECT_GT(filter.heading_rad(), 1.0 * kDeg);
  EXPECT_EQ(filter.bias_rad_per_m(), bias);
  EXPECT_EQ(filter.biasStd_rad_per_m(), bias_std);
  // WHEN learning is on again, the same reading moves b too (ψ and b are correlated by the
  // metre driven)
  filter.setBiasLearning(true);
  EXPECT_EQ(filter.updateShift(3.0 * kDeg, 0.0, 1.0), FilterVerdict::kAccepted);
  EXPECT_GT(filter.bias_rad_per_m(), bias);
  EXPECT_LT(filter.biasStd_rad_per_m(), bias_std);
}

TEST(DriftFilter, AReadingFromFramesFurtherBackSeesLessOfTheDrift) {
  // GIVEN a filter that has learnt a drift of 2°/m left (readings of a truth that drifts so)
  DriftFilter learnt;
  learnt.reset(withBias());
  Truth truth{0.0, 0.0};
  for (int k = 0; k < 400; ++k) {
    truth.psi_rad += 2.0 * kDeg * 0.015;
    truth.drive(0.015);
    learnt.predict(0.015, 0.0);
    (void)learnt.updateShift(truth.shift(learnt.params()), 0.0, 1.0);
    (void)learnt.updateGround(truth.ground(), kLookahead_m, 0.0, 1.0);
  }
  ASSERT_GT(learnt.bias_rad_per_m(), 1.0 * kDeg);
  // WHEN two copies read the heading they hold now, one from frames taken now, the other from
  // frames 0.5 m back (the drift has turned the robot b·0.5 further left since them)
  // (the shift also reads k·y of the lateral offset)
  const double held =
      learnt.heading_rad() + learnt.params().shift_lateral_rad_per_m * learnt.lateral_m();
  DriftFilter now = learnt;
  DriftFilter back = learnt;
  EXPECT_EQ(now.updateShift(held, 0.0, 1.0, 0.0), FilterVerdict::kAccepted);
  const double now_mahalanobis2 = now.lastMahalanobis2();
  EXPECT_EQ(back.updateShift(held, 0.0, 1.0, 0.5), FilterVerdict::kAccepted);
  // THEN the first confirms the state (no innovation); the second expected a reading b·0.5
  // lower, so it takes the heading now to be further left
  EXPECT_NEAR(now.heading_rad(), learnt.heading_rad(), 1e-9);
  EXPECT_LT(now_mahalanobis2, 1e-12);
  EXPECT_GT(back.lastMahalanobis2(), 0.1);
  EXPECT_GT(back.heading_rad(), now.heading_rad());
}

TEST(DriftFilter, AHeadingReadingAtTheStartKeepsAWrongFirstFloorReadingOffTheHeading) {
  // GIVEN a replay that starts 10° right of the taught heading, the start check having read
  // that from the route's start view
  DriftFilter seeded;
  const DriftFilter plain;
  // WHEN the filter takes the start check's heading with σ 2°
  EXPECT_EQ(seeded.updateHeading(-10.0 * kDeg, 2.0 * kDeg), FilterVerdict::kAccepted);
  // THEN it believes that heading (its prior of ~11° weighs little), sure of it to within the
  // reading's σ, and y is untouched
  EXPECT_NEAR(seeded.heading_rad(), -10.0 * kDeg, 0.5 * kDeg);
  EXPECT_LT(seeded.headingStd_rad(), 2.0 * kDeg);
  EXPECT_LT(seeded.headingStd_rad(), 0.2 * plain.headingStd_rad());
  EXPECT_EQ(seeded.lateral_m(), 0.0);
  EXPECT_EQ(seeded.lateralStd_m(), plain.lateralStd_m());
  // AND a first floor reading from a wrong peak that says the robot is on the path (L = 0;
  // 2.5 m ahead at −10° the truth is −0.44 m) moves the heading by under a degree and a half:
  // the lateral offset, less known at the start, takes most of it
  EXPECT_EQ(seeded.updateGround(0.0, kLookahead_m, 0.0, 1.0), FilterVerdict::kAccepted);
  EXPECT_NEAR(seeded.heading_rad(), -10.0 * kDeg, 1.5 * kDeg);
  // AND a reading without a usable σ or value is not offered at all
  DriftFilter other;
  EXPECT_EQ(other.updateHeading(-10.0 * kDeg, 0.0), FilterVerdict::kNone);
  EXPECT_EQ(other.updateHeading(-10.0 * kDeg, -1.0), FilterVerdict::kNone);
  EXPECT_EQ(other.updateHeading(NAN, 2.0 * kDeg), FilterVerdict::kNone);
  EXPECT_EQ(other.heading_rad(), 0.0);
  EXPECT_EQ(other.headingStd_rad(), plain.headingStd_rad());
  EXPECT_EQ(other.accepted() + other.rejected(), 0U);
}

TEST(DriftFilter, ValidateRefusesBadParameters) {
  EXPECT_FALSE(validate(DriftFilterParams{}).has_value());
  const auto bad = [](auto change) {
    DriftFilterParams p;
    change(p);
    return validate(p).has_value();
  };
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.initial_heading_std_rad = 0.0; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.lateral_process_std_m = -1.0; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.shift_std_rad = NAN; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.shift_lateral_rad_per_m = -0.1; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.min_confidence = 0.0; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.gate_sigma = 0.0; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.reset_after_rejections = 0; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.initial_bias_std_rad_per_m = -0.01; }));
  EXPECT_TRUE(bad([](DriftFilterParams& p) { p.bias_process_std_rad_per_m = INFINITY; }));
  EXPECT_FALSE(validate(withBias()).has_value());
}

}  // namespace
}  // namespace divsnav::core
