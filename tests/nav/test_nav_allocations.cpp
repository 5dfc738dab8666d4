// Counts heap allocations of the replay step: after warm-up, onFrame() and command() must not
// allocate (DESIGN.md §3, §5). Its own executable because it replaces the global operator new.
#include <gtest/gtest.h>

#include <vector>

#include "allocation_counter.h"
#include "divsnav/nav/replay_controller.h"
#include "divsnav/nav/teach_recorder.h"
#include "replay_fixture.h"
#include "stage_stream.h"

namespace divsnav::nav {
namespace {

struct Count {
  long allocations = -1;
  int estimates = 0;
};

Count allocationsDuringReplay(ControlMode mode, int shift_px, bool stabilize = true) {
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = mode;
  nav.stabilize = stabilize;
  if (!stabilize) {
    nav.correction_turn_rate_radps = 0.1;  // raw frames: below the pause threshold
  }
  const Route route = test::teachStraight(divs, nav, 400, [](double) { return 0.0; });
  ReplayController controller;
  if (controller.configure(divs, nav, test::SyntheticSequence::kWidth,
                           test::SyntheticSequence::kHeight) ||
      !controller.start(&route, {})) {
    return {};
  }
  test::ReplayDriver driver(controller, shift_px);
  for (int i = 0; i < 200; ++i) {
    (void)driver.tick();  // warm-up: the synthetic frame buffer reaches its size here
  }
  const auto before = divsnav::test::allocations();
  int estimates = 0;
  for (int i = 0; i < 1500 && !controller.finished(); ++i) {
    estimates += driver.tick().estimate ? 1 : 0;
  }
  const auto after = divsnav::test::allocations();
  return Count{static_cast<long>(after - before), estimates};
}

TEST(NavAllocations, ReplayStepAllocatesNothingAfterWarmUp) {
  // GIVEN a started replay WHEN hundreds of frames and commands go through it
  // THEN no heap allocation happens, in either closed-loop mode (manoeuvres included)
  const Count continuous = allocationsDuringReplay(ControlMode::kContinuous, 4);
  EXPECT_EQ(continuous.allocations, 0);
  EXPECT_GT(continuous.estimates, 20);  // the loop really estimated frames
  const Count raw = allocationsDuringReplay(ControlMode::kContinuous, 4, false);
  EXPECT_EQ(raw.allocations, 0);
  EXPECT_GT(raw.estimates, 20);
  const Count paper = allocationsDuringReplay(ControlMode::kPaper, 4);
  EXPECT_EQ(paper.allocations, 0);
  EXPECT_GE(paper.estimates, 3);  // estimates, each followed by a manoeuvre and a blind refill
}

TEST(NavAllocations, EveryStageStepAllocatesNothingAfterWarmUp) {
  // GIVEN the estimation and driving stages wired by hand (as the daemon's threads run them)
  for (const ControlMode mode : {ControlMode::kPaper, ControlMode::kContinuous}) {
    core::DivsParams divs;
    divs.window_frames = 8;
    NavParams nav;
    nav.mode = mode;
    const Route route = test::teachStraight(divs, nav, 400, [](double d) {
      return d > 3.0 && d < 3.4 ? 0.5 : 0.0;  // a turn: estimation pauses and resumes
    });
    test::Stages stages;
    ASSERT_TRUE(stages.start(divs, nav, route));
    test::SyntheticSequence sequence;
    (void)test::runLockstep(stages, sequence, 4, 200, nullptr, nullptr);  // warm-up
    // WHEN every step of both stages runs to the route's end
    const auto before = divsnav::test::allocations();
    const int estimates = test::runLockstep(stages, sequence, 4, 8000, nullptr, nullptr);
    const auto after = divsnav::test::allocations();
    // THEN none of them allocates, and they really estimated and finished
    EXPECT_EQ(after - before, 0U) << toString(mode);
    EXPECT_GT(estimates, 3) << toString(mode);
    EXPECT_EQ(stages.driving.state(), DrivingState::kFinished) << toString(mode);
  }
}

TEST(NavAllocations, TeachStartAndStepAllocateNothingAfterTakingTheRoute) {
  // GIVEN a recorder that recorded a route and handed it over WHEN a new teach starts (the
  // button, on the real-time path) and runs through its stage steps (operator commands and
  // frames) THEN neither start() nor step() allocates (the synthetic frames are sized in
  // round 0)
  core::DivsParams divs;
  divs.window_frames = 8;
  TeachRecorder recorder;
  ASSERT_FALSE(recorder.configure(divs, NavParams{}, test::SyntheticSequence::kWidth,
                                  test::SyntheticSequence::kHeight, 500));
  test::SyntheticSequence sequence;
  for (int round = 0; round < 2; ++round) {
    const auto before = divsnav::test::allocations();
    recorder.start(msg::Odometry{});
    int vectors = 0;
    for (int k = 0; k < 100; ++k) {
      const msg::Odometry odometry = test::taughtOdometry(k);
      const std::int64_t t_ns = odometry.timestamp_ns;
      recorder.step(
          msg::VelocityCommand{t_ns, msg::Twist{0.3, 0.0}, msg::CommandSource::kOperator});
      const FrameInput frame = makeFrameInput(sequence.frame(k, 0), t_ns, odometry);
      vectors += recorder.step(frame, t_ns) == TeachFrameResult::kVector ? 1 : 0;
    }
    if (round > 0) {
      EXPECT_EQ(divsnav::test::allocations() - before, 0U);
    }
    EXPECT_GT(vectors, 80);
    const Route route = recorder.takeRoute();
    ASSERT_EQ(route.profileSize(), 100U);
    EXPECT_NEAR(route.command(99).linear_mps, 0.3, 1e-3);  // the operator's command went in
  }
}

TEST(NavAllocations, CounterSeesAllocations) {
  // GIVEN the counting operator new WHEN a vector allocates THEN the counter moves
  const auto before = divsnav::test::allocations();
  std::vector<int> v(100);
  v.resize(10000);
  EXPECT_GE(divsnav::test::allocations() - before, 2U);
}

}  // namespace
}  // namespace divsnav::nav
