// core::DistanceScale: odometry's distance error from visual correspondence's teach distances.
#include <gtest/gtest.h>

#include <cmath>

#include "divsnav/core/distance_scale.h"

namespace divsnav::core {
namespace {

TEST(DistanceScale, StartsAtOneAndForgetsOnReset) {
  DistanceScale scale;
  EXPECT_EQ(scale.scale(), 1.0);
  for (int i = 1; i <= 50; ++i) {
    const double d = 0.1 * i;
    EXPECT_TRUE(scale.offer(d, 1.05 * d) || d < 0.5);
  }
  EXPECT_NE(scale.scale(), 1.0);
  scale.reset();
  EXPECT_EQ(scale.scale(), 1.0);
  EXPECT_EQ(scale.readings(), 0u);
}

TEST(DistanceScale, RecoversAFivePercentErrorFromJitteredMatches) {
  // GIVEN readings along 10 m whose teach distance runs 5 % ahead of odometry, each matched
  // vector off by up to ±3 selected frames (±4.5 cm, a fixed pattern)
  DistanceScale scale;
  const double jitter[] = {0.045, -0.03, 0.015, 0.0, -0.045, 0.03, -0.015};
  for (int i = 0; i < 660; ++i) {
    const double d = 0.015 * i;
    (void)scale.offer(d, 1.05 * d + jitter[i % 7]);
  }
  // THEN the scale is 1.05 to within 0.3 % (≤ 3 cm over the 10 m)
  EXPECT_NEAR(scale.scale(), 1.05, 0.003);
}

TEST(DistanceScale, IgnoresTheStartAndGatesAMatchThatRanAhead) {
  DistanceScale scale;
  // GIVEN readings before 0.5 m (where one frame's error is a large slope): ignored
  EXPECT_FALSE(scale.offer(0.2, 0.5));
  EXPECT_EQ(scale.scale(), 1.0);
  // GIVEN an exact 2 % error over 3 m
  for (int i = 40; i < 200; ++i) {
    EXPECT_TRUE(scale.offer(0.015 * i, 1.02 * 0.015 * i));
  }
  EXPECT_NEAR(scale.scale(), 1.02, 1e-9);
  // WHEN a match lands 1 m ahead (a look-alike stretch) THEN it is refused, the scale kept
  EXPECT_FALSE(scale.offer(3.0, 4.06));
  EXPECT_NEAR(scale.scale(), 1.02, 1e-9);
}

TEST(DistanceScale, IsBoundedByTheLargestError) {
  // GIVEN the first readings saying the route runs 50 % ahead THEN the scale stops at 1.15
  DistanceScale scale;
  for (int i = 40; i < 60; ++i) {
    (void)scale.offer(0.015 * i, 1.5 * 0.015 * i);
  }
  EXPECT_NEAR(scale.scale(), 1.15, 1e-12);
  EXPECT_FALSE(std::isnan(scale.scale()));
  EXPECT_FALSE(scale.offer(std::nan(""), 1.0));
}

}  // namespace
}  // namespace divsnav::core
