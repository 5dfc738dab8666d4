// Host-only tests of the status LED's blink pattern, with synthetic times (no GPIO, no clock).
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "divsnav/hardware/led_pattern.h"

namespace divsnav::hw {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

// The times in [from_ns, to_ns) at which the level changes, found by following nextChangeNs()
// and checked against level() on both sides of each change.
std::vector<std::int64_t> changes(const LedPattern& p, std::int64_t from_ns, std::int64_t to_ns) {
  std::vector<std::int64_t> out;
  std::int64_t t = from_ns;
  for (;;) {
    const std::int64_t next = p.nextChangeNs(t);
    EXPECT_GT(next, t);
    if (next >= to_ns)
      break;
    EXPECT_EQ(p.level(next - 1), p.level(t)) << "level changed before nextChangeNs " << next;
    EXPECT_NE(p.level(next), p.level(next - 1)) << "no change at nextChangeNs " << next;
    out.push_back(next);
    t = next;
  }
  return out;
}

TEST(LedPattern, StartsOffAndSteadyModesNeverChange) {
  // GIVEN a new pattern THEN it is off and never changes
  LedPattern p;
  EXPECT_EQ(p.mode(), LedMode::kOff);
  EXPECT_FALSE(p.level(0));
  EXPECT_FALSE(p.level(123'456 * kMs));
  EXPECT_EQ(p.nextChangeNs(5 * kMs), kNever);
  // WHEN on THEN lit at every time, still no change
  p.set(LedMode::kOn, 10 * kMs);
  EXPECT_TRUE(p.level(10 * kMs));
  EXPECT_TRUE(p.level(10'000'000 * kMs));
  EXPECT_EQ(p.nextChangeNs(10 * kMs), kNever);
  // WHEN off again THEN dark
  p.set(LedMode::kOff, 20 * kMs);
  EXPECT_FALSE(p.level(20 * kMs));
  EXPECT_EQ(p.nextChangeNs(20 * kMs), kNever);
}

TEST(LedPattern, SlowBlinkIsHalfASecondOnHalfASecondOffAtOneHertz) {
  // GIVEN slow 1 Hz WHEN slow blink starts at 100 ms
  LedPattern p(1.0, 5.0);
  EXPECT_EQ(p.slowPeriodNs(), 1000 * kMs);
  p.set(LedMode::kSlowBlink, 100 * kMs);
  // THEN lit at once, for 500 ms, then dark 500 ms, and again
  EXPECT_TRUE(p.level(100 * kMs));
  EXPECT_TRUE(p.level(600 * kMs - 1));
  EXPECT_FALSE(p.level(600 * kMs));
  EXPECT_FALSE(p.level(1100 * kMs - 1));
  EXPECT_TRUE(p.level(1100 * kMs));
  // AND nextChangeNs names exactly those instants
  EXPECT_EQ(p.nextChangeNs(100 * kMs), 600 * kMs);
  EXPECT_EQ(p.nextChangeNs(599 * kMs), 600 * kMs);
  EXPECT_EQ(p.nextChangeNs(600 * kMs), 1100 * kMs);
  EXPECT_EQ(p.nextChangeNs(1100 * kMs - 1), 1100 * kMs);
  EXPECT_EQ(changes(p, 100 * kMs, 3100 * kMs),
            (std::vector<std::int64_t>{600 * kMs, 1100 * kMs, 1600 * kMs, 2100 * kMs, 2600 * kMs}));
}

TEST(LedPattern, FastBlinkAtFiveHertzChangesEveryHundredMilliseconds) {
  // GIVEN fast 5 Hz WHEN fast blink starts at 0
  LedPattern p(1.0, 5.0);
  EXPECT_EQ(p.fastPeriodNs(), 200 * kMs);
  p.set(LedMode::kFastBlink, 0);
  // THEN 10 changes per second, 100 ms apart, lit on even tenths
  const auto c = changes(p, 0, 1000 * kMs + 1);
  ASSERT_EQ(c.size(), 10u);
  for (std::size_t i = 0; i < c.size(); ++i)
    EXPECT_EQ(c[i], static_cast<std::int64_t>(i + 1) * 100 * kMs);
  EXPECT_TRUE(p.level(50 * kMs));
  EXPECT_FALSE(p.level(150 * kMs));
  EXPECT_TRUE(p.level(250 * kMs));
}

TEST(LedPattern, OtherRatesGiveTheirPeriods) {
  // GIVEN 2 Hz slow, 8 Hz fast
  LedPattern p(2.0, 8.0);
  EXPECT_EQ(p.slowPeriodNs(), 500 * kMs);
  EXPECT_EQ(p.fastPeriodNs(), 125 * kMs);
  // WHEN slow blink THEN changes every 250 ms
  p.set(LedMode::kSlowBlink, 7);
  EXPECT_EQ(changes(p, 7, 7 + 1000 * kMs),
            (std::vector<std::int64_t>{7 + 250 * kMs, 7 + 500 * kMs, 7 + 750 * kMs}));
  // WHEN fast blink THEN every 62.5 ms (integer ns)
  p.set(LedMode::kFastBlink, 0);
  EXPECT_EQ(p.nextChangeNs(0), 62'500'000);
  EXPECT_EQ(p.nextChangeNs(62'500'000), 125'000'000);
}

TEST(LedPattern, ShortFlashIsAnEighthOfTheSlowPeriod) {
  // GIVEN slow 1 Hz WHEN the short flash (paused) starts at 0
  LedPattern p(1.0, 5.0);
  p.set(LedMode::kShortFlash, 0);
  // THEN lit 125 ms, dark 875 ms, every second
  EXPECT_TRUE(p.level(0));
  EXPECT_TRUE(p.level(125 * kMs - 1));
  EXPECT_FALSE(p.level(125 * kMs));
  EXPECT_FALSE(p.level(1000 * kMs - 1));
  EXPECT_TRUE(p.level(1000 * kMs));
  EXPECT_EQ(changes(p, 0, 2000 * kMs + 1),
            (std::vector<std::int64_t>{125 * kMs, 1000 * kMs, 1125 * kMs, 2000 * kMs}));
}

TEST(LedPattern, ModeChangeRestartsThePhase) {
  // GIVEN a slow blink started at 0, dark at 700 ms
  LedPattern p(1.0, 5.0);
  p.set(LedMode::kSlowBlink, 0);
  EXPECT_FALSE(p.level(700 * kMs));
  // WHEN the mode becomes fast blink at 700 ms
  p.set(LedMode::kFastBlink, 700 * kMs);
  // THEN lit at once, and its changes count from 700 ms
  EXPECT_TRUE(p.level(700 * kMs));
  EXPECT_EQ(p.phaseStartNs(), 700 * kMs);
  EXPECT_EQ(p.nextChangeNs(700 * kMs), 800 * kMs);
  EXPECT_FALSE(p.level(800 * kMs));
  // WHEN back to slow blink at 950 ms THEN lit at once, until 1450 ms
  p.set(LedMode::kSlowBlink, 950 * kMs);
  EXPECT_TRUE(p.level(950 * kMs));
  EXPECT_EQ(p.nextChangeNs(950 * kMs), 1450 * kMs);
  // WHEN the same mode is set again, later THEN the phase is kept (set() every cycle is fine)
  p.set(LedMode::kSlowBlink, 1300 * kMs);
  EXPECT_EQ(p.phaseStartNs(), 950 * kMs);
  EXPECT_EQ(p.nextChangeNs(1300 * kMs), 1450 * kMs);
  // WHEN on, then slow blink while dark would have been due THEN lit at once
  p.set(LedMode::kOn, 2000 * kMs);
  p.set(LedMode::kSlowBlink, 2600 * kMs);
  EXPECT_TRUE(p.level(2600 * kMs));
  EXPECT_EQ(p.nextChangeNs(2600 * kMs), 3100 * kMs);
}

TEST(LedPattern, NoDriftOverLongTimes) {
  // GIVEN a fast blink at 3 Hz (period 333,333,333 ns: 1e9/3 is not whole) started at 5 s
  LedPattern p(1.0, 3.0);
  const std::int64_t period = p.fastPeriodNs();
  EXPECT_EQ(period, 333'333'333);
  const std::int64_t start = 5'000 * kMs;
  p.set(LedMode::kFastBlink, start);
  // WHEN a thread follows nextChangeNs for 30 days of blinking (checked at sample points)
  const std::int64_t n = 30LL * 24 * 3600 * 3;  // whole periods
  const std::int64_t t = start + n * period;
  // THEN the phase there is exactly that of the start: lit, on for period/2
  EXPECT_TRUE(p.level(t));
  EXPECT_EQ(p.nextChangeNs(t), t + period / 2);
  EXPECT_FALSE(p.level(t + period / 2));
  EXPECT_EQ(p.nextChangeNs(t + period / 2), t + period);
  EXPECT_FALSE(p.level(t - 1));
  // (an odd period keeps its whole length: on floor(T/2), off the rest)
  EXPECT_EQ(p.nextChangeNs(start + period / 2), start + period);
  // AND stepping change by change for 10,000 periods ends exactly on the expected instant
  std::int64_t now = start;
  for (int i = 0; i < 20'000; ++i)
    now = p.nextChangeNs(now);
  EXPECT_EQ(now, start + 10'000 * period);
}

TEST(LedPattern, BadRatesAreClampedNotCrashed) {
  // GIVEN rates out of range THEN clamped periods, never zero
  LedPattern p(0.0, 1e12);
  EXPECT_EQ(p.slowPeriodNs(), 100'000 * kMs);  // 0.01 Hz
  EXPECT_EQ(p.fastPeriodNs(), 1 * kMs);        // 1000 Hz
  LedPattern q(-5.0, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(q.slowPeriodNs(), 100'000 * kMs);
  EXPECT_EQ(q.fastPeriodNs(), 200 * kMs);  // NaN: the default 5 Hz
  LedPattern inf(std::numeric_limits<double>::infinity(), 5.0);
  EXPECT_EQ(inf.slowPeriodNs(), 1 * kMs);
  // AND near the end of time nextChangeNs saturates instead of overflowing
  q.set(LedMode::kSlowBlink, 0);
  EXPECT_EQ(q.nextChangeNs(kNever - 10), kNever);
}

TEST(LedPattern, TimeBeforeThePhaseStartFollowsThePattern) {
  // GIVEN a slow blink started at 10 s THEN 200 ms before it is dark (the previous half),
  // 700 ms before it is lit, as if the pattern had run earlier
  LedPattern p(1.0, 5.0);
  p.set(LedMode::kSlowBlink, 10'000 * kMs);
  EXPECT_FALSE(p.level(9'800 * kMs));
  EXPECT_TRUE(p.level(9'300 * kMs));
  EXPECT_EQ(p.nextChangeNs(9'800 * kMs), 10'000 * kMs);
}

TEST(LedPattern, DaemonModesMapAsIssueTenSays) {
  EXPECT_EQ(ledModeFor(msg::Mode::kIdle), LedMode::kOff);
  EXPECT_EQ(ledModeFor(msg::Mode::kTeaching), LedMode::kSlowBlink);
  EXPECT_EQ(ledModeFor(msg::Mode::kReplaying), LedMode::kOn);
  EXPECT_EQ(ledModeFor(msg::Mode::kFault), LedMode::kFastBlink);
  // paused: distinct from every other mode
  const LedMode paused = ledModeFor(msg::Mode::kPaused);
  EXPECT_EQ(paused, LedMode::kShortFlash);
  for (msg::Mode m :
       {msg::Mode::kIdle, msg::Mode::kTeaching, msg::Mode::kReplaying, msg::Mode::kFault})
    EXPECT_NE(ledModeFor(m), paused);
  // an out-of-range value shows as a fault
  EXPECT_EQ(ledModeFor(static_cast<msg::Mode>(200)), LedMode::kFastBlink);
}

}  // namespace
}  // namespace divsnav::hw
