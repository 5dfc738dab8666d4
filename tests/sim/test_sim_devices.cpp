// Simulated devices for lockstep runs: SimClock (time moved by the simulation, sleepUntil
// advancing it) and SimButton (press() gives the GPIO button's short/long press events).
#include <gtest/gtest.h>

#include <cstdint>

#include "divsnav/hardware/button.h"
#include "divsnav/hardware/debouncer.h"
#include "divsnav/sim/sim_button.h"
#include "divsnav/sim/sim_clock.h"

namespace {

using divsnav::hw::ButtonEvent;
using divsnav::hw::ButtonPress;
using divsnav::hw::Status;
using divsnav::sim::SimButton;
using divsnav::sim::SimClock;

constexpr std::int64_t kMs = 1'000'000;

TEST(SimClock, TimeMovesOnlyWhenTheSimulationMovesIt) {
  SimClock clock(5 * kMs);
  EXPECT_EQ(clock.nowNs(), 5 * kMs);
  clock.advanceBy(10 * kMs);
  EXPECT_EQ(clock.nowNs(), 15 * kMs);
  clock.advanceTo(12 * kMs);  // never backwards
  EXPECT_EQ(clock.nowNs(), 15 * kMs);
  clock.advanceBy(-1);
  EXPECT_EQ(clock.nowNs(), 15 * kMs);
}

TEST(SimClock, SleepUntilAdvancesToTheDeadlineAndReturnsAtOnce) {
  // GIVEN a fixed-rate loop of 10 ms periods on simulated time
  SimClock clock;
  divsnav::hw::Clock& base = clock;
  std::int64_t next = 0;
  for (int i = 0; i < 5; ++i) {
    next += 10 * kMs;
    base.sleepUntil(next);
    // THEN each sleep ends exactly at its deadline, never before
    EXPECT_EQ(base.nowNs(), next);
    EXPECT_EQ(clock.lastDeadlineNs(), next);
  }
  EXPECT_EQ(clock.sleeps(), 5u);
  // AND a deadline already passed leaves the time alone
  base.sleepUntil(1 * kMs);
  EXPECT_EQ(base.nowNs(), 50 * kMs);
}

class SimButtonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(button_.configure(), Status::kOk);
    ASSERT_EQ(button_.activate(), Status::kOk);
  }
  /// Runs the clock in 1 ms steps for \a ms, collecting the events read.
  int run(int ms, ButtonEvent* last) {
    int events = 0;
    for (int i = 0; i < ms; ++i) {
      clock_.advanceBy(kMs);
      ButtonEvent e;
      while (button_.read(e, 100) == Status::kOk) {
        *last = e;
        ++events;
      }
    }
    return events;
  }
  SimClock clock_{1000 * kMs};
  divsnav::hw::DebounceConfig config_{};  // 20 ms settle, 1 s long press (the GPIO defaults)
  SimButton button_{clock_, config_};
};

TEST_F(SimButtonTest, AShortPressIsOneShortEvent) {
  // WHEN the button is pressed for 200 ms
  ASSERT_TRUE(button_.press(200 * kMs));
  ButtonEvent e;
  // THEN nothing before the release has settled, then one short press at the press edge
  EXPECT_EQ(run(200, &e), 0);
  EXPECT_EQ(run(100, &e), 1);
  EXPECT_EQ(e.press, ButtonPress::kShort);
  EXPECT_EQ(e.timestamp_ns, 1000 * kMs);
  EXPECT_EQ(e.duration_ns, 200 * kMs);
}

TEST_F(SimButtonTest, ALongPressIsOneLongEvent) {
  ASSERT_TRUE(button_.press(1500 * kMs));
  ButtonEvent e;
  EXPECT_EQ(run(1600, &e), 1);
  EXPECT_EQ(e.press, ButtonPress::kLong);
  EXPECT_EQ(e.duration_ns, 1500 * kMs);
}

TEST_F(SimButtonTest, BouncingContactsStillGiveOnePress) {
  // GIVEN edges that bounce three times each (1 ms apart, within the 20 ms settle time)
  ASSERT_TRUE(button_.press(300 * kMs, 3));
  ButtonEvent e;
  EXPECT_EQ(run(400, &e), 1);
  EXPECT_EQ(e.press, ButtonPress::kShort);
  EXPECT_EQ(e.timestamp_ns, 1000 * kMs);
}

TEST_F(SimButtonTest, ReadNeverBlocksAndTwoPressesAreTwoEvents) {
  ButtonEvent e;
  EXPECT_EQ(button_.read(e, 1000), Status::kTimeout);  // at once, simulated time unchanged
  EXPECT_EQ(clock_.nowNs(), 1000 * kMs);
  ASSERT_TRUE(button_.press(100 * kMs));
  EXPECT_FALSE(button_.press(100 * kMs)) << "overlaps the first press";
  EXPECT_EQ(run(200, &e), 1);
  ASSERT_TRUE(button_.press(1200 * kMs));
  EXPECT_EQ(run(1300, &e), 1);
  EXPECT_EQ(e.press, ButtonPress::kLong);
}

TEST(SimButton, LifecycleIsEnforced) {
  SimClock clock;
  SimButton button(clock);
  ButtonEvent e;
  EXPECT_EQ(button.read(e, 0), Status::kError);
  EXPECT_FALSE(button.lastError().empty());
  EXPECT_EQ(button.activate(), Status::kError);
  ASSERT_EQ(button.configure(), Status::kOk);
  ASSERT_EQ(button.activate(), Status::kOk);
  EXPECT_EQ(button.deactivate(), Status::kOk);
  button.cleanup();
  EXPECT_EQ(button.configure(), Status::kOk);
}

}  // namespace
