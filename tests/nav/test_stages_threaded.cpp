// The estimation and driving stages on two threads, joined by the lock-free handoffs the daemon
// uses (an SPSC ring each way for frames and estimates, a latest-value slot for the driving
// stage's feedback), give bit-identical commands to the lockstep run over the same recorded
// stream of messages — so the stages share nothing but messages.
//
// Determinism: each message says where in the stream it was produced. The estimation thread
// takes frame k with the feedback the driving thread published after the last event before
// it; the driving thread takes frame k's estimate before the next command. These are exactly
// the data dependencies of the lockstep run; nothing else orders the threads.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "divsnav/pipeline/latest_slot.h"
#include "divsnav/pipeline/spsc_ring.h"
#include "stage_stream.h"

namespace divsnav::nav {
namespace {

struct Published {
  msg::DrivingFeedback feedback;
  std::uint64_t events_done = 0;  // stream events the driving thread has taken
};

struct FrameHandle {
  std::uint64_t event = 0;  // index into the stream (pixels stay in the stream's store)
};

struct ThreadedRun {
  std::vector<msg::VelocityCommand> commands;
  std::vector<msg::DriftEstimate> estimates;
};

ThreadedRun runThreaded(test::Stages& stages, const test::StageStream& stream) {
  pipeline::SpscRing<FrameHandle, 8> frames;            // capture → estimation
  pipeline::SpscRing<msg::DriftEstimate, 8> estimates;  // estimation → driving
  pipeline::LatestSlot<Published> feedback;             // driving → estimation
  (void)feedback.write(Published{stages.driving.feedback(), 0});
  std::size_t frame_count = 0;
  for (const test::StageEvent& e : stream.events) {
    frame_count += e.frame ? 1 : 0;
  }
  ThreadedRun run;
  run.estimates.reserve(frame_count);

  std::thread estimation([&] {
    for (std::size_t n = 0; n < frame_count; ++n) {
      FrameHandle handle;
      while (!frames.tryPop(handle)) {
        std::this_thread::yield();
      }
      Published latest;
      while (feedback.read(latest) == 0 || latest.events_done != handle.event) {
        std::this_thread::yield();  // the feedback as of the event before this frame
      }
      stages.estimation.step(latest.feedback);
      const test::StageEvent& event = stream.events[handle.event];
      const msg::DriftEstimate out =
          stages.estimation.step(stream.frameInput(event), event.odometry.timestamp_ns);
      while (!estimates.tryPush(out)) {
        std::this_thread::yield();
      }
    }
  });
  std::thread driving([&] {
    for (std::size_t i = 0; i < stream.events.size(); ++i) {
      const test::StageEvent& event = stream.events[i];
      if (event.frame) {
        msg::DriftEstimate in;
        while (!estimates.tryPop(in)) {
          std::this_thread::yield();
        }
        run.estimates.push_back(in);
        (void)stages.driving.step(in, event.odometry.timestamp_ns);
      } else {
        run.commands.push_back(stages.driving.step(event.odometry, event.odometry.timestamp_ns));
      }
      (void)feedback.write(Published{stages.driving.feedback(), i + 1});
    }
  });
  for (std::size_t i = 0; i < stream.events.size(); ++i) {
    if (stream.events[i].frame) {
      while (!frames.tryPush(FrameHandle{i})) {
        std::this_thread::yield();
      }
    }
  }
  estimation.join();
  driving.join();
  return run;
}

struct Case {
  const char* name;
  ControlMode mode;
  bool stabilize;
  core::CorrespondenceMode correspondence;
  int shift_px;
};

class StagesThreaded : public ::testing::TestWithParam<Case> {};

TEST_P(StagesThreaded, CommandsAreBitIdenticalToTheLockstepRun) {
  const Case& c = GetParam();
  core::DivsParams divs;
  divs.window_frames = 8;
  divs.correspondence = c.correspondence;
  NavParams nav;
  nav.mode = c.mode;
  nav.stabilize = c.stabilize;
  if (!c.stabilize) {
    nav.correction_turn_rate_radps = 0.1;  // raw frames: below the pause threshold
  }
  // A taught route with a turn in the middle, so estimation pauses and resumes too.
  const Route route =
      test::teachStraight(divs, nav, 400, [](double d) { return d > 3.0 && d < 3.4 ? 0.5 : 0.0; });
  ASSERT_GT(route.vectorCount(), 100U);

  // GIVEN the stream of messages of a closed-loop lockstep replay
  test::Stages lockstep;
  ASSERT_TRUE(lockstep.start(divs, nav, route));
  test::StageStream stream;
  const std::vector<msg::VelocityCommand> expected =
      test::recordLockstep(lockstep, c.shift_px, 8000, stream);
  ASSERT_EQ(lockstep.driving.state(), DrivingState::kFinished) << "the replay reached its end";

  // WHEN fresh stages run it on two threads through the ring and the slot
  test::Stages threaded;
  ASSERT_TRUE(threaded.start(divs, nav, route));
  const ThreadedRun run = runThreaded(threaded, stream);

  // THEN every command is the same, bit for bit, and the replay really steered
  ASSERT_EQ(run.commands.size(), expected.size());
  std::size_t differing = 0;
  std::size_t steering = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    differing += test::sameBits(run.commands[i], expected[i]) ? 0 : 1;
    steering += expected[i].twist.angular_radps != 0.0 ? 1 : 0;
  }
  EXPECT_EQ(differing, 0U);
  EXPECT_GT(steering, 50U) << "the commands must steer, or the comparison proves little";
  std::size_t estimated = 0;
  for (const msg::DriftEstimate& e : run.estimates) {
    estimated += e.status == msg::EstimateStatus::kEstimate ? 1 : 0;
  }
  EXPECT_GT(estimated, 3U);
  EXPECT_EQ(threaded.driving.maneuverCount(), lockstep.driving.maneuverCount());
  EXPECT_EQ(threaded.driving.reacquireCount(), lockstep.driving.reacquireCount());
  EXPECT_EQ(threaded.estimation.timeZeroEpoch(), lockstep.estimation.timeZeroEpoch());
}

INSTANTIATE_TEST_SUITE_P(
    Modes, StagesThreaded,
    ::testing::Values(
        Case{"paper", ControlMode::kPaper, true, core::CorrespondenceMode::kDistance, 4},
        Case{"continuous", ControlMode::kContinuous, true, core::CorrespondenceMode::kDistance, 4},
        Case{"continuous_raw", ControlMode::kContinuous, false, core::CorrespondenceMode::kDistance,
             4},
        Case{"paper_time", ControlMode::kPaper, true, core::CorrespondenceMode::kTime, 4},
        Case{"continuous_index", ControlMode::kContinuous, true, core::CorrespondenceMode::kIndex,
             -4}),
    [](const ::testing::TestParamInfo<Case>& param) { return std::string(param.param.name); });

TEST(StagesLockstep, TheControllerIsTheLockstepRun) {
  // GIVEN the same route and camera WHEN ReplayController and the hand-wired stages replay it
  // THEN their commands agree bit for bit (the controller adds nothing to the stages)
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = ControlMode::kPaper;
  const Route route = test::teachStraight(divs, nav, 300, [](double) { return 0.0; });
  test::Stages stages;
  ASSERT_TRUE(stages.start(divs, nav, route));
  test::StageStream stream;
  const std::vector<msg::VelocityCommand> expected = test::recordLockstep(stages, 4, 3000, stream);
  ReplayController controller;
  ASSERT_TRUE(test::configureAndStart(controller, divs, nav, route));
  test::ReplayDriver driver(controller, 4);
  std::size_t differing = 0;
  for (const msg::VelocityCommand& e : expected) {
    (void)driver.tick();
    const msg::Twist& c = driver.lastCommand();
    differing += std::memcmp(&c, &e.twist, sizeof c) == 0 ? 0 : 1;
  }
  EXPECT_EQ(differing, 0U);
  EXPECT_GT(controller.maneuverCount(), 0);
  EXPECT_EQ(controller.maneuverCount(), stages.driving.maneuverCount());
}

// Runs piece b on a thread of its own while a runs on the caller's (a thread per call: slow,
// but a real second thread, as divsd's ParallelWorker).
class ThreadPerCallRunner final : public ParallelRunner {
 public:
  void runBoth(Task a, void* a_context, Task b, void* b_context) override {
    std::thread other([b, b_context] { b(b_context); });
    a(a_context);
    other.join();
    ++calls;
  }
  int calls = 0;
};

TEST(StagesLockstep, TheFloorOnASecondThreadChangesNoBit) {
  // GIVEN a continuous replay whose estimation stage steers by the floor too
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = ControlMode::kContinuous;
  const Route route =
      test::teachStraight(divs, nav, 300, [](double d) { return d > 2.0 && d < 2.3 ? 0.5 : 0.0; });
  test::Stages serial;
  ASSERT_TRUE(serial.start(divs, nav, route));
  ASSERT_TRUE(serial.estimation.groundSteers()) << "no floor piece: the test would prove little";
  test::StageStream stream;
  const std::vector<msg::VelocityCommand> expected = test::recordLockstep(serial, 4, 6000, stream);
  // WHEN the same replay runs with the image's and the floor's pieces on two threads
  test::Stages parallel;
  ThreadPerCallRunner runner;
  parallel.estimation.setParallelRunner(&runner);
  ASSERT_TRUE(parallel.start(divs, nav, route));
  test::StageStream parallel_stream;
  const std::vector<msg::VelocityCommand> got =
      test::recordLockstep(parallel, 4, 6000, parallel_stream);
  // THEN every command is the same, bit for bit, and the pieces did run apart
  ASSERT_EQ(got.size(), expected.size());
  std::size_t differing = 0;
  std::size_t steering = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    differing += test::sameBits(got[i], expected[i]) ? 0 : 1;
    steering += expected[i].twist.angular_radps != 0.0 ? 1 : 0;
  }
  EXPECT_EQ(differing, 0U);
  EXPECT_GT(steering, 50U);
  EXPECT_GT(runner.calls, 100);
}

TEST(StagesLockstep, StoppedStagesIgnoreFramesAndCommandZero) {
  // GIVEN stages that have replayed part of a route
  core::DivsParams divs;
  divs.window_frames = 8;
  NavParams nav;
  nav.mode = ControlMode::kContinuous;
  const Route route = test::teachStraight(divs, nav, 300, [](double) { return 0.0; });
  test::Stages stages;
  ASSERT_TRUE(stages.start(divs, nav, route));
  test::SyntheticSequence sequence;
  ASSERT_GT(test::runLockstep(stages, sequence, 4, 500, nullptr, nullptr), 0);
  // WHEN both are stopped
  stages.estimation.stop();
  stages.driving.stop();
  // THEN a frame is not used, the command is a zero stop, and the feedback says not running
  const msg::Odometry odometry{6'000'000'000, 1.8, msg::Pose2{1.8, 0.0, 0.0}};
  stages.estimation.step(stages.driving.feedback());
  const msg::DriftEstimate e =
      stages.estimation.step(makeFrameInput(sequence.frame(90, 4), odometry.timestamp_ns, odometry),
                             odometry.timestamp_ns);
  EXPECT_EQ(e.use, msg::FrameUse::kNotRunning);
  EXPECT_EQ(stages.estimation.state(), EstimationState::kIdle);
  const msg::VelocityCommand c = stages.driving.step(odometry, odometry.timestamp_ns);
  EXPECT_EQ(c.twist.linear_mps, 0.0);
  EXPECT_EQ(c.twist.angular_radps, 0.0);
  EXPECT_EQ(c.source, msg::CommandSource::kSafety);
  EXPECT_FALSE(stages.driving.feedback().running);
}

}  // namespace
}  // namespace divsnav::nav
