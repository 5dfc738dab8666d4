// Wheel odometry: straight lines, turns, arcs, counter wrap and reset, feeding FrameSelector.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "divsnav/core/frame_selector.h"
#include "divsnav/nav/wheel_odometry.h"

namespace {

using divsnav::nav::WheelOdometry;
using divsnav::nav::WheelOdometryConfig;

constexpr double kRadPerCount = 1e-4;

std::int32_t counts(double rad) {
  return static_cast<std::int32_t>(std::llround(rad / kRadPerCount));
}

TEST(WheelOdometry, FirstSampleOnlySetsTheReference) {
  WheelOdometry odo;
  // GIVEN an odometry that has seen nothing WHEN the first sample has large counts
  EXPECT_FALSE(odo.update(123456, -98765));
  // THEN nothing moved
  EXPECT_EQ(odo.distance(), 0.0);
  EXPECT_EQ(odo.pose().x_m, 0.0);
}

TEST(WheelOdometry, StraightLine) {
  // GIVEN wheels of 0.1 m radius WHEN both turn 10 rad forward in 100 samples
  WheelOdometry odo;
  (void)odo.update(0, 0);
  for (int i = 1; i <= 100; ++i)
    (void)odo.update(counts(0.1 * i), counts(0.1 * i));
  // THEN the base went 1 m straight ahead
  EXPECT_NEAR(odo.pose().x_m, 1.0, 1e-9);
  EXPECT_NEAR(odo.pose().y_m, 0.0, 1e-12);
  EXPECT_NEAR(odo.pose().theta_rad, 0.0, 1e-12);
  EXPECT_NEAR(odo.distance(), 1.0, 1e-9);
  EXPECT_NEAR(odo.signedDistance(), 1.0, 1e-9);
}

TEST(WheelOdometry, TurnOnTheSpotAddsNoDistance) {
  // GIVEN track 0.4 m, radius 0.1 m WHEN left turns −π rad and right +π rad
  WheelOdometry odo;
  (void)odo.update(0, 0);
  for (int i = 1; i <= 50; ++i) {
    const double a = std::numbers::pi * i / 50.0;
    (void)odo.update(counts(-a), counts(a));
  }
  // THEN the heading grew by 2·0.1·π/0.4 = π/2 (counter-clockwise) and the centre stayed
  EXPECT_NEAR(odo.pose().theta_rad, std::numbers::pi / 2, 1e-3);
  EXPECT_NEAR(odo.pose().x_m, 0.0, 1e-9);
  EXPECT_NEAR(odo.pose().y_m, 0.0, 1e-9);
  EXPECT_NEAR(odo.distance(), 0.0, 1e-9);
}

TEST(WheelOdometry, ArcIsIntegratedExactlyEvenInCoarseSteps) {
  // GIVEN a circle of radius R = 1 m to the left: wheel paths (R ∓ 0.2)·2π
  WheelOdometryConfig config;
  config.max_step_rad = 1e9;  // allow the deliberately coarse steps below
  WheelOdometry odo(config);
  const double r = 0.1;
  const double left_total = (1.0 - 0.2) * 2 * std::numbers::pi / r;
  const double right_total = (1.0 + 0.2) * 2 * std::numbers::pi / r;
  (void)odo.update(0, 0);
  // WHEN the half circle is reported in only 4 samples
  for (int i = 1; i <= 4; ++i) {
    (void)odo.update(counts(left_total * i / 8.0), counts(right_total * i / 8.0));
  }
  // THEN the pose is the far side of the circle (0, 2R), heading π, and the path is π·R
  EXPECT_NEAR(odo.pose().x_m, 0.0, 1e-4);
  EXPECT_NEAR(odo.pose().y_m, 2.0, 1e-4);
  EXPECT_NEAR(odo.pose().theta_rad, std::numbers::pi, 1e-4);
  EXPECT_NEAR(odo.distance(), std::numbers::pi, 1e-4);
}

TEST(WheelOdometry, CounterWrapIsInvisible) {
  // GIVEN counts just below INT32_MAX
  WheelOdometry odo;
  const std::int32_t start = std::numeric_limits<std::int32_t>::max() - 500;
  (void)odo.update(start, start);
  // WHEN the wheels move 1000 counts forward, past the wrap (to INT32_MIN + 499)
  const auto wrapped = static_cast<std::int32_t>(std::numeric_limits<std::int32_t>::min() + 499);
  EXPECT_TRUE(odo.update(wrapped, wrapped));
  // THEN the base moved 1000 · 1e-4 rad · 0.1 m = 0.01 m forward
  EXPECT_NEAR(odo.distance(), 0.01, 1e-12);
  EXPECT_NEAR(odo.pose().x_m, 0.01, 1e-12);
  EXPECT_EQ(odo.resets(), 0u);
}

TEST(WheelOdometry, CounterResetReReferencesWithoutMoving) {
  // GIVEN 0.5 m travelled
  WheelOdometry odo;
  (void)odo.update(0, 0);
  (void)odo.update(counts(5.0), counts(5.0));
  ASSERT_NEAR(odo.distance(), 0.5, 1e-9);
  // WHEN the firmware restarts (counts back near 0: a 5 rad step back is plausible, so use
  // a long run first)
  for (int i = 1; i <= 100; ++i)
    (void)odo.update(counts(5.0 + 1.0 * i), counts(5.0 + 1.0 * i));
  ASSERT_NEAR(odo.distance(), 10.5, 1e-6);
  EXPECT_FALSE(odo.update(counts(0.01), counts(0.01)));
  // THEN nothing moved, one reset is counted, and motion continues from the new reference
  EXPECT_NEAR(odo.distance(), 10.5, 1e-6);
  EXPECT_EQ(odo.resets(), 1u);
  EXPECT_TRUE(odo.update(counts(0.11), counts(0.11)));
  EXPECT_NEAR(odo.distance(), 10.51, 1e-6);
}

TEST(WheelOdometry, ReversingAddsPathLengthButSubtractsSignedDistance) {
  WheelOdometry odo;
  (void)odo.update(0, 0);
  (void)odo.update(counts(2.0), counts(2.0));  // +0.2 m
  (void)odo.update(counts(1.0), counts(1.0));  // −0.1 m
  EXPECT_NEAR(odo.distance(), 0.3, 1e-9);
  EXPECT_NEAR(odo.signedDistance(), 0.1, 1e-9);
  EXPECT_NEAR(odo.pose().x_m, 0.1, 1e-9);
}

TEST(WheelOdometry, UnequalCalibratedRadiiCurveTheTrack) {
  // GIVEN a right wheel 1 % larger than the left WHEN both turn the same angle
  WheelOdometryConfig config;
  config.geometry.right_wheel_radius_m = 0.101;
  WheelOdometry odo(config);
  (void)odo.update(0, 0);
  (void)odo.update(counts(10.0), counts(10.0));
  // THEN the base turned left by (1.01 − 1.0)/0.4 rad and went (1.0 + 1.01)/2 m
  EXPECT_NEAR(odo.pose().theta_rad, 0.01 / 0.4, 1e-9);
  EXPECT_NEAR(odo.distance(), 1.005, 1e-9);
}

TEST(WheelOdometry, DistanceDrivesTheFrameSelectorEvery15mm) {
  // GIVEN odometry at 0.4 m/s sampled at 100 Hz (4 mm per sample) and q = 0.015 m
  WheelOdometry odo;
  divsnav::core::FrameSelector selector(0.015);
  (void)odo.update(0, 0);
  int selected = 0;
  // WHEN 1 s of frames, one per encoder sample, is offered with the odometry distance
  for (int i = 1; i <= 100; ++i) {
    const double wheel_rad = 0.004 * i / 0.1;
    (void)odo.update(counts(wheel_rad), counts(wheel_rad));
    if (selector.offer(odo.distance()))
      ++selected;
  }
  // THEN the first frame is the reference, the second (8 mm) the first moving one, and then
  // every 4th sample reaches 15 mm (at 24, 40, … 392 mm: 24 more) — 25 in all
  EXPECT_EQ(selected, 25);
}

}  // namespace
