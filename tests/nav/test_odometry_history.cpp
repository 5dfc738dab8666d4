// OdometryHistory: interpolation between samples (angle-aware), hold and staleness after the
// newest, too old before the oldest, ring overwrite, ordering.
#include <gtest/gtest.h>

#include <cstdint>
#include <numbers>

#include "divsnav/nav/odometry_history.h"

namespace {

using divsnav::msg::Odometry;
using divsnav::msg::Pose2;
using divsnav::nav::OdometryHistory;
using divsnav::nav::OdometryLookupStatus;

constexpr std::int64_t kMs = 1'000'000;

Odometry sample(std::int64_t t_ns, double distance_m, double x_m, double y_m, double theta_rad) {
  return Odometry{t_ns, distance_m, Pose2{x_m, y_m, theta_rad}};
}

OdometryHistory configured(std::size_t capacity = 8, std::int64_t hold_ns = 20 * kMs) {
  OdometryHistory h;
  EXPECT_FALSE(h.configure(capacity, hold_ns).has_value());
  return h;
}

TEST(OdometryHistory, RefusesBadConfigurationAndPushesBeforeIt) {
  OdometryHistory h;
  EXPECT_FALSE(h.push(sample(1, 0, 0, 0, 0)));
  EXPECT_EQ(h.refused(), 1u);
  EXPECT_TRUE(h.configure(1, 0).has_value());
  EXPECT_TRUE(h.configure(4, -1).has_value());
}

TEST(OdometryHistory, EmptyIsNotValid) {
  const OdometryHistory h = configured();
  const auto r = h.at(5);
  EXPECT_EQ(r.status, OdometryLookupStatus::kEmpty);
  EXPECT_FALSE(r.valid());
  EXPECT_EQ(r.odometry.timestamp_ns, 5);
}

TEST(OdometryHistory, InterpolatesLinearlyBetweenTheTwoSamplesAroundTheTime) {
  // GIVEN samples at 10 ms and 20 ms
  OdometryHistory h = configured();
  ASSERT_TRUE(h.push(sample(10 * kMs, 1.0, 1.0, 0.0, 0.0)));
  ASSERT_TRUE(h.push(sample(20 * kMs, 1.004, 1.004, 0.002, 0.1)));
  // WHEN asked a quarter of the way
  const auto r = h.at(12'500'000);
  // THEN everything is a quarter of the way, stamped with the asked time
  ASSERT_EQ(r.status, OdometryLookupStatus::kInterpolated);
  EXPECT_TRUE(r.valid());
  EXPECT_EQ(r.odometry.timestamp_ns, 12'500'000);
  EXPECT_NEAR(r.odometry.distance_m, 1.001, 1e-12);
  EXPECT_NEAR(r.odometry.pose.x_m, 1.001, 1e-12);
  EXPECT_NEAR(r.odometry.pose.y_m, 0.0005, 1e-12);
  EXPECT_NEAR(r.odometry.pose.theta_rad, 0.025, 1e-12);
  // AND on a sample it is that sample
  EXPECT_DOUBLE_EQ(h.at(10 * kMs).odometry.distance_m, 1.0);
  EXPECT_DOUBLE_EQ(h.at(20 * kMs).odometry.distance_m, 1.004);
  EXPECT_EQ(h.at(20 * kMs).status, OdometryLookupStatus::kInterpolated);
}

TEST(OdometryHistory, HeadingIsInterpolatedTheShortWayAcrossPi) {
  // GIVEN a heading going from just below +π to just above −π (a 0.2 rad left turn)
  OdometryHistory h = configured();
  const double pi = std::numbers::pi;
  ASSERT_TRUE(h.push(sample(0, 0, 0, 0, pi - 0.1)));
  ASSERT_TRUE(h.push(sample(10 * kMs, 0, 0, 0, -pi + 0.1)));
  // WHEN asked halfway THEN the heading is ±π, not 0
  const double theta = h.at(5 * kMs).odometry.pose.theta_rad;
  EXPECT_NEAR(std::abs(theta), pi, 1e-12);
  // AND three quarters of the way it is −π + 0.05
  EXPECT_NEAR(h.at(7'500'000).odometry.pose.theta_rad, -pi + 0.05, 1e-12);
}

TEST(OdometryHistory, AfterTheNewestItHoldsWithinTheBoundAndIsStaleBeyond) {
  OdometryHistory h = configured(8, 20 * kMs);
  ASSERT_TRUE(h.push(sample(0, 0.0, 0.0, 0, 0)));
  ASSERT_TRUE(h.push(sample(10 * kMs, 0.003, 0.003, 0, 0)));
  // WHEN asked 20 ms after the newest THEN the newest, held, still valid
  const auto held = h.at(30 * kMs);
  EXPECT_EQ(held.status, OdometryLookupStatus::kHeld);
  EXPECT_TRUE(held.valid());
  EXPECT_DOUBLE_EQ(held.odometry.distance_m, 0.003);
  EXPECT_EQ(held.odometry.timestamp_ns, 30 * kMs);
  // WHEN asked later than that THEN stale: not valid
  const auto stale = h.at(30 * kMs + 1);
  EXPECT_EQ(stale.status, OdometryLookupStatus::kStale);
  EXPECT_FALSE(stale.valid());
}

TEST(OdometryHistory, BeforeTheOldestIsTooOld) {
  // GIVEN a ring of 4 that has seen 6 samples (10 … 60 ms): 30 … 60 ms are kept
  OdometryHistory h = configured(4);
  for (int i = 1; i <= 6; ++i)
    ASSERT_TRUE(h.push(sample(i * 10 * kMs, 0.01 * i, 0.01 * i, 0, 0)));
  EXPECT_EQ(h.size(), 4u);
  EXPECT_EQ(h.oldest().timestamp_ns, 30 * kMs);
  EXPECT_EQ(h.newest().timestamp_ns, 60 * kMs);
  // THEN 29 ms is too old, 30 ms is the oldest, 45 ms is interpolated
  EXPECT_EQ(h.at(29 * kMs).status, OdometryLookupStatus::kTooOld);
  EXPECT_FALSE(h.at(29 * kMs).valid());
  EXPECT_DOUBLE_EQ(h.at(30 * kMs).odometry.distance_m, 0.03);
  EXPECT_NEAR(h.at(45 * kMs).odometry.distance_m, 0.045, 1e-12);
}

TEST(OdometryHistory, BinarySearchFindsTheRightPairInAWrappedRing) {
  OdometryHistory h = configured(16);
  for (int i = 0; i < 100; ++i)
    ASSERT_TRUE(h.push(sample(i * 10 * kMs, 0.004 * i, 0.004 * i, 0, 0)));
  for (int i = 84; i < 99; ++i) {
    const auto r = h.at(i * 10 * kMs + 7 * kMs);
    ASSERT_EQ(r.status, OdometryLookupStatus::kInterpolated) << i;
    EXPECT_NEAR(r.odometry.distance_m, 0.004 * (i + 0.7), 1e-12) << i;
  }
}

TEST(OdometryHistory, OutOfOrderSamplesAreRefusedEqualTimesAccepted) {
  OdometryHistory h = configured();
  ASSERT_TRUE(h.push(sample(10, 0.1, 0, 0, 0)));
  EXPECT_FALSE(h.push(sample(9, 0.2, 0, 0, 0)));
  EXPECT_EQ(h.refused(), 1u);
  EXPECT_TRUE(h.push(sample(10, 0.2, 0, 0, 0)));
  EXPECT_TRUE(h.push(sample(20, 0.3, 0, 0, 0)));
  // Between a duplicated time and the next: from the later of the duplicates
  EXPECT_NEAR(h.at(15).odometry.distance_m, 0.25, 1e-12);
  h.clear();
  EXPECT_TRUE(h.empty());
  EXPECT_TRUE(h.push(sample(1, 0, 0, 0, 0)));
}

}  // namespace
