// Host-only tests of the teach button's debounce and press classification, with synthetic edge
// timestamps (no GPIO, no clock).
#include <gtest/gtest.h>

#include <optional>

#include "divsnav/hardware/debouncer.h"

namespace divsnav::hw {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// settle 20 ms, long press from 1000 ms.
Debouncer makeDebouncer() {
  return Debouncer({.settle_ns = 20 * kMs, .long_press_ns = 1000 * kMs});
}

TEST(Debouncer, CleanPressGivesOneShortEventAtRelease) {
  // GIVEN a released button
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  // WHEN pressed at 100 ms and released at 300 ms
  EXPECT_FALSE(d.edge(true, 100 * kMs));
  EXPECT_FALSE(d.poll(119 * kMs));  // not settled yet
  EXPECT_FALSE(d.poll(120 * kMs));  // settles: pressed, no event yet
  EXPECT_TRUE(d.pressed());
  EXPECT_FALSE(d.edge(false, 300 * kMs));
  EXPECT_FALSE(d.poll(319 * kMs));
  // THEN the release settling gives one short press of 200 ms stamped at the press
  const std::optional<ButtonEvent> e = d.poll(320 * kMs);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->press, ButtonPress::kShort);
  EXPECT_EQ(e->timestamp_ns, 100 * kMs);
  EXPECT_EQ(e->duration_ns, 200 * kMs);
  EXPECT_FALSE(d.pressed());
  // AND nothing more
  EXPECT_FALSE(d.poll(10'000 * kMs));
}

TEST(Debouncer, BouncesOneMillisecondApartGiveExactlyOnePress) {
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  int events = 0;
  std::optional<ButtonEvent> last;
  const auto feed = [&](bool level, std::int64_t t) {
    if (auto e = d.edge(level, t)) {
      ++events;
      last = e;
    }
  };
  // GIVEN a press at 100 ms that bounces 4 times, 1 ms apart, and a bouncing release at 400 ms
  for (int i = 0; i < 9; ++i)
    feed(i % 2 == 0, (100 + i) * kMs);  // ends pressed at 108 ms
  for (int i = 0; i < 9; ++i)
    feed(i % 2 != 0, (400 + i) * kMs);  // ends released at 408 ms
  // WHEN time passes the settle time
  if (auto e = d.poll(500 * kMs)) {
    ++events;
    last = e;
  }
  // THEN one short press, from the first press edge to the first release edge
  ASSERT_EQ(events, 1);
  EXPECT_EQ(last->press, ButtonPress::kShort);
  EXPECT_EQ(last->timestamp_ns, 100 * kMs);
  EXPECT_EQ(last->duration_ns, 300 * kMs);
}

TEST(Debouncer, GlitchShorterThanSettleTimeIsIgnored) {
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  // GIVEN a 5 ms spike on a released button
  EXPECT_FALSE(d.edge(true, 100 * kMs));
  EXPECT_FALSE(d.edge(false, 105 * kMs));
  // THEN it never becomes a press
  EXPECT_FALSE(d.poll(200 * kMs));
  EXPECT_FALSE(d.pressed());
  EXPECT_FALSE(d.nextDeadline().has_value());
}

TEST(Debouncer, LongPressThresholdIsInclusive) {
  // GIVEN a press held exactly the long-press duration THEN it is long
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  EXPECT_FALSE(d.edge(true, 0 + 10 * kMs));
  EXPECT_FALSE(d.edge(false, 1010 * kMs));  // the press settled at 30 ms inside this call
  auto e = d.poll(2000 * kMs);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->press, ButtonPress::kLong);
  EXPECT_EQ(e->duration_ns, 1000 * kMs);
  // GIVEN one held 1 ns less THEN it is short
  EXPECT_FALSE(d.edge(true, 3000 * kMs));
  EXPECT_FALSE(d.edge(false, 4000 * kMs - 1));
  e = d.poll(5000 * kMs);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->press, ButtonPress::kShort);
}

TEST(Debouncer, NextDeadlineIsLastEdgePlusSettleTime) {
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  EXPECT_FALSE(d.nextDeadline().has_value());
  // GIVEN edges at 100 and 103 ms THEN the level settles at 123 ms
  EXPECT_FALSE(d.edge(true, 100 * kMs));
  EXPECT_FALSE(d.edge(false, 103 * kMs));
  EXPECT_FALSE(d.edge(true, 103 * kMs + 1));
  ASSERT_TRUE(d.nextDeadline().has_value());
  EXPECT_EQ(*d.nextDeadline(), 123 * kMs + 1);
}

TEST(Debouncer, RepeatedLevelIsNotAnEdge) {
  // GIVEN a press, then the same level reported again 15 ms later (a lost edge)
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  EXPECT_FALSE(d.edge(true, 100 * kMs));
  EXPECT_FALSE(d.edge(true, 115 * kMs));
  // THEN the settle time still counts from the first edge
  EXPECT_FALSE(d.poll(120 * kMs));
  EXPECT_TRUE(d.pressed());
}

TEST(Debouncer, PressUnderWayAtResetGivesNoEvent) {
  // GIVEN the button already held when the debouncer starts
  Debouncer d = makeDebouncer();
  d.reset(true, 0);
  EXPECT_TRUE(d.pressed());
  // WHEN it is released THEN no event: its start (and so its kind) is unknown
  EXPECT_FALSE(d.edge(false, 50 * kMs));
  EXPECT_FALSE(d.poll(100 * kMs));
  EXPECT_FALSE(d.pressed());
  // AND the next full press is reported normally
  EXPECT_FALSE(d.edge(true, 200 * kMs));
  EXPECT_FALSE(d.edge(false, 300 * kMs));
  const auto e = d.poll(400 * kMs);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->timestamp_ns, 200 * kMs);
}

TEST(Debouncer, ZeroSettleTimeFollowsEveryEdge) {
  // GIVEN no debounce at all THEN a 1 ms pulse is a press
  Debouncer d({.settle_ns = 0, .long_press_ns = 1000 * kMs});
  d.reset(false, 0);
  EXPECT_FALSE(d.edge(true, 10 * kMs));
  EXPECT_FALSE(d.edge(false, 11 * kMs));
  const auto e = d.poll(11 * kMs);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->duration_ns, 1 * kMs);
}

TEST(Debouncer, RawLevelFollowsEdgesWhileTheStableOneWaits) {
  // GIVEN a released button WHEN an edge arrives THEN the raw level changes at once
  Debouncer d = makeDebouncer();
  d.reset(false, 0);
  EXPECT_FALSE(d.rawPressed());
  EXPECT_FALSE(d.edge(true, 100 * kMs));
  EXPECT_TRUE(d.rawPressed());
  // AND the debounced level only after the settle time
  EXPECT_FALSE(d.pressed());
  EXPECT_FALSE(d.poll(120 * kMs));
  EXPECT_TRUE(d.pressed());
}

}  // namespace
}  // namespace divsnav::hw
