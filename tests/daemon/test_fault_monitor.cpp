#include <gtest/gtest.h>

#include "divsnav/daemon/fault_monitor.h"
#include "divsnav/daemon/latency_histogram.h"

namespace divsnav::daemon {
namespace {

using msg::FaultKind;
constexpr std::int64_t kMs = 1'000'000;

FaultInputs fresh(std::int64_t now_ns) {
  FaultInputs in;
  in.now_ns = now_ns;
  in.last_frame_ns = now_ns - 10 * kMs;
  in.last_odometry_ns = now_ns - 5 * kMs;
  in.last_heartbeat_ns = now_ns - 50 * kMs;
  return in;
}

TEST(FaultMonitor, FreshInputsRaiseNothing) {
  FaultMonitor m;
  m.start(1000 * kMs);
  EXPECT_EQ(m.evaluate(fresh(5000 * kMs)), 0U);
  EXPECT_FALSE(m.any());
}

TEST(FaultMonitor, NeverHeardIsStaleOnlyAfterTheGrace) {
  FaultLimits limits;
  limits.startup_grace_ns = 2000 * kMs;
  FaultMonitor m(limits);
  m.start(1000 * kMs);
  FaultInputs in;
  in.now_ns = 2999 * kMs;
  EXPECT_EQ(m.evaluate(in), 0U);
  in.now_ns = 3001 * kMs;
  const std::uint32_t raised = m.evaluate(in);
  EXPECT_NE(raised & FaultMonitor::bit(FaultKind::kCameraStale), 0U);
  EXPECT_NE(raised & FaultMonitor::bit(FaultKind::kOdometryStale), 0U);
  EXPECT_NE(raised & FaultMonitor::bit(FaultKind::kHeartbeatLost), 0U);
  EXPECT_EQ(m.onsetNs(FaultKind::kCameraStale), 3000 * kMs);  // the grace's end
}

TEST(FaultMonitor, OnsetIsLastInputPlusLimitAndClearsWhenTheDeviceReturns) {
  FaultLimits limits;
  limits.camera_stale_ns = 300 * kMs;
  FaultMonitor m(limits);
  m.start(0);
  FaultInputs in = fresh(10'000 * kMs);
  in.last_frame_ns = 9'600 * kMs;  // 400 ms ago
  const std::uint32_t raised = m.evaluate(in);
  EXPECT_EQ(raised, FaultMonitor::bit(FaultKind::kCameraStale));
  EXPECT_EQ(m.onsetNs(FaultKind::kCameraStale), 9'900 * kMs);
  EXPECT_STREQ(m.reason(FaultKind::kCameraStale), "camera frames stopped");
  // Raised once: a second evaluation reports nothing new.
  in.now_ns += 20 * kMs;
  EXPECT_EQ(m.evaluate(in), 0U);
  EXPECT_TRUE(m.active(FaultKind::kCameraStale));
  // Frames again: cleared.
  in.last_frame_ns = in.now_ns - kMs;
  EXPECT_EQ(m.evaluate(in), 0U);
  EXPECT_FALSE(m.any());
}

TEST(FaultMonitor, BusOffFollowsTheLink) {
  FaultMonitor m;
  m.start(0);
  FaultInputs in = fresh(10'000 * kMs);
  in.bus_off_since_ns = 9'990 * kMs;
  EXPECT_EQ(m.evaluate(in), FaultMonitor::bit(FaultKind::kBusOff));
  EXPECT_EQ(m.onsetNs(FaultKind::kBusOff), 9'990 * kMs);
  in.bus_off_since_ns = 0;
  (void)m.evaluate(in);
  EXPECT_FALSE(m.active(FaultKind::kBusOff));
}

TEST(FaultMonitor, LowConfidenceIsLatchedUntilCleared) {
  FaultLimits limits;
  limits.low_confidence_ns = 3000 * kMs;
  FaultMonitor m(limits);
  m.start(0);
  FaultInputs in = fresh(10'000 * kMs);
  in.replay_driving = true;
  in.last_usable_estimate_ns = 7'500 * kMs;  // 2.5 s ago: not yet
  EXPECT_EQ(m.evaluate(in), 0U);
  in.now_ns = 10'600 * kMs;
  in.last_frame_ns = in.now_ns - kMs;
  in.last_odometry_ns = in.now_ns - kMs;
  in.last_heartbeat_ns = in.now_ns - kMs;
  EXPECT_EQ(m.evaluate(in), FaultMonitor::bit(FaultKind::kLowConfidence));
  EXPECT_EQ(m.onsetNs(FaultKind::kLowConfidence), 10'500 * kMs);
  // A usable estimate does not clear it by itself...
  in.last_usable_estimate_ns = in.now_ns;
  (void)m.evaluate(in);
  EXPECT_TRUE(m.active(FaultKind::kLowConfidence));
  // ...clearLatched() does.
  m.clearLatched();
  EXPECT_FALSE(m.any());
  // The estimation stage's distance limit raises it too.
  in.low_confidence_distance = true;
  EXPECT_EQ(m.evaluate(in), FaultMonitor::bit(FaultKind::kLowConfidence));
}

TEST(FaultMonitor, NotDrivingMeansNoLowConfidenceByTime) {
  FaultMonitor m;
  m.start(0);
  FaultInputs in = fresh(100'000 * kMs);
  in.last_usable_estimate_ns = kMs;
  in.replay_driving = false;
  EXPECT_EQ(m.evaluate(in), 0U);
}

TEST(LatencyHistogram, PercentilesOfKnownSamples) {
  LatencyHistogram h;
  EXPECT_EQ(h.percentile_us(99.0), 0.0);
  for (int i = 1; i <= 100; ++i) {
    h.add(static_cast<std::int64_t>(i) * 10'000);  // 10, 20, …, 1000 µs
  }
  EXPECT_EQ(h.count(), 100U);
  EXPECT_DOUBLE_EQ(h.max_us(), 1000.0);
  EXPECT_NEAR(h.percentile_us(50.0), 500.0, 1.0);
  EXPECT_NEAR(h.percentile_us(99.0), 990.0, 1.0);
  EXPECT_DOUBLE_EQ(h.percentile_us(100.0), 1000.0);
}

TEST(LatencyHistogram, CoarseRangeAndOverflowNeverExceedTheMax) {
  LatencyHistogram h;
  h.add(10 * kMs);    // 10 ms: coarse buckets
  h.add(5000 * kMs);  // 5 s: overflow
  EXPECT_NEAR(h.percentile_us(50.0), 10'000.0, 1000.0);
  EXPECT_DOUBLE_EQ(h.percentile_us(100.0), 5'000'000.0);
  h.add(-5);  // counted as 0
  EXPECT_EQ(h.count(), 3U);
  h.clear();
  EXPECT_EQ(h.count(), 0U);
}

}  // namespace
}  // namespace divsnav::daemon
