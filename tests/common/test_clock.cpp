// monotonicNowNs: the daemon's one time base.

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "divsnav/common/clock.h"
#include "divsnav/core/units.h"

namespace divsnav::common {
namespace {

TEST(Clock, MonotonicNowNeverGoesBackAndAdvancesWithTime) {
  // GIVEN two readings 20 ms apart
  const std::int64_t a = monotonicNowNs();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::int64_t b = monotonicNowNs();
  // THEN the second is later by at least the sleep, and agrees with std::chrono::steady_clock
  // (CLOCK_MONOTONIC on Linux) to within a second
  EXPECT_GE(b - a, 20 * core::kNsPerMs);
  const auto steady = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
  EXPECT_LT(std::abs(steady - monotonicNowNs()), core::kNsPerS);
  for (int i = 0; i < 1000; ++i) {
    const std::int64_t c = monotonicNowNs();
    ASSERT_GE(c, b);
  }
}

TEST(Clock, RealtimeNowIsTheWallClock) {
  const auto system = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  EXPECT_LT(std::abs(system - realtimeNowNs()), core::kNsPerS);
}

TEST(Units, ConstantsAreConsistent) {
  EXPECT_DOUBLE_EQ(180.0 * core::kRadPerDeg, 3.141592653589793);
  EXPECT_DOUBLE_EQ(core::kRadPerDeg * core::kDegPerRad, 1.0);
  EXPECT_EQ(core::kNsPerS, 1000 * core::kNsPerMs);
  EXPECT_EQ(core::kNsPerMs, 1000 * core::kNsPerUs);
  EXPECT_EQ(core::nsToS(1'500'000'000), 1.5);
  EXPECT_EQ(core::nsToS(1), 1e-9);
}

}  // namespace
}  // namespace divsnav::common
