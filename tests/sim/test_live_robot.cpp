// The live simulated robot (`divsd --sim`): its scaled clock, and its backends used the way
// the daemon uses them, on real threads, against the world thread.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "divsnav/common/clock.h"
#include "divsnav/common/cpu_affinity.h"
#include "divsnav/core/units.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/live_robot.h"
#include "live_robot_fixture.h"

namespace divsnav::sim {
namespace {

using test::Capture;
using test::Host;
using test::simSleep;
using test::simWaitFor;
using test::smallScenario;
using test::startRobot;

double wallS() {
  return static_cast<double>(common::monotonicNowNs()) * 1e-9;
}

bool faultBit(const LiveTruth& t, LiveFault f) {
  return (t.active_faults & (1u << static_cast<unsigned>(f))) != 0;
}

TEST(LiveClock, RunsKTimesWallTime) {
  for (const double k : {1.0, 10.0}) {
    // GIVEN a clock at K
    LiveClock clock(k);
    const std::int64_t sim0 = clock.nowNs();
    const double wall0 = wallS();
    // WHEN 200 ms of wall time pass
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const double wall = wallS() - wall0;
    const double sim = static_cast<double>(clock.nowNs() - sim0) * 1e-9;
    // THEN K times as much simulated time passed
    EXPECT_NEAR(sim / wall, k, 0.01 * k) << "K = " << k;
    EXPECT_GE(sim0, LiveClock::kStartNs);
    // AND sleepUntil() sleeps the deadline's wall time, never returning early
    const std::int64_t deadline = clock.nowNs() + static_cast<std::int64_t>(0.1e9 * k);
    const double before = wallS();
    clock.sleepUntil(deadline);
    EXPECT_GE(clock.nowNs(), deadline);
    EXPECT_NEAR(wallS() - before, 0.1, 0.03) << "K = " << k;
    // AND the wall deadline of a simulated time is when the clock reaches it
    const std::int64_t target = clock.nowNs() + static_cast<std::int64_t>(0.05e9 * k);
    const std::int64_t wall_deadline = clock.wallDeadlineNs(target);
    EXPECT_NEAR(static_cast<double>(wall_deadline - common::monotonicNowNs()) * 1e-9, 0.05, 0.01);
  }
}

TEST(LiveClock, NeverGoesBackwardsAcrossThreads) {
  LiveClock clock(7.0);
  std::atomic<int> backwards{0};
  auto run = [&] {
    std::int64_t last = 0;
    for (int i = 0; i < 200000; ++i) {
      const std::int64_t now = clock.nowNs();
      if (now < last) {
        backwards.fetch_add(1);
      }
      last = now;
    }
  };
  std::thread a(run), b(run);
  a.join();
  b.join();
  EXPECT_EQ(backwards.load(), 0);
}

TEST(LiveRobot, RefusesBadSpeedsAndCallsBeforeStart) {
  const Scenario s = smallScenario();
  std::string error;
  EXPECT_EQ(LiveRobot::create(s, 0.05, &error), nullptr);
  EXPECT_NE(error.find("speed"), std::string::npos) << error;
  EXPECT_EQ(LiveRobot::create(s, std::nan(""), &error), nullptr);
  std::unique_ptr<LiveRobot> robot = LiveRobot::create(s, 1.0, &error);
  ASSERT_TRUE(robot) << error;
  EXPECT_FALSE(robot->running());
  EXPECT_FALSE(robot->pressButton(false));
  EXPECT_TRUE(robot->injectFault(LiveFault::kBusOff, 1.0));
  EXPECT_TRUE(robot->place(0.0, 0.0));
  EXPECT_TRUE(robot->setTeaching(true));
  EXPECT_FALSE(robot->start());
  EXPECT_TRUE(robot->running());
  EXPECT_TRUE(robot->start());  // twice
  robot->stop();
  EXPECT_FALSE(robot->running());
  EXPECT_TRUE(robot->start());  // stopped is final
}

/// The allowed-CPU list (/proc's Cpus_allowed_list) of this process's thread named \a name.
std::string cpusOfThread(const std::string& name) {
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string n;
    std::getline(comm, n);
    if (n != name) {
      continue;
    }
    std::ifstream status(task.path() / "status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("Cpus_allowed_list:", 0) == 0) {
        return line.substr(line.find_first_not_of(" \t", sizeof "Cpus_allowed_list:" - 1));
      }
    }
  }
  return "no thread " + name;
}

TEST(LiveRobot, TheWorldThreadRunsOnTheCpuItIsGiven) {
  const std::optional<common::AllowedCpus> cpus = common::allowedCpus();
  ASSERT_TRUE(cpus);
  if (cpus->count < 2) {
    GTEST_SKIP() << "one CPU: nothing to pin to";
  }
  LiveRobotOptions options;
  options.world_cpu = cpus->first;
  std::string error;
  std::unique_ptr<LiveRobot> robot = LiveRobot::create(smallScenario(), 1.0, &error, options);
  ASSERT_TRUE(robot) << error;
  ASSERT_FALSE(robot->start());
  // The thread names and pins itself as it starts: look until it has.
  std::string seen;
  for (int i = 0; i < 200 && seen != std::to_string(cpus->first); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    seen = cpusOfThread(LiveRobot::kWorldThreadName);
  }
  EXPECT_EQ(seen, std::to_string(cpus->first));
  robot->stop();
  // Unpinned (the default), it may run on any allowed CPU.
  std::unique_ptr<LiveRobot> free_robot = LiveRobot::create(smallScenario(), 1.0, &error);
  ASSERT_TRUE(free_robot) << error;
  ASSERT_FALSE(free_robot->start());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NE(cpusOfThread(LiveRobot::kWorldThreadName), std::to_string(cpus->first));
  free_robot->stop();
}

TEST(LiveRobot, FaultNamesRoundTrip) {
  for (int i = 0; i < static_cast<int>(LiveFault::kCount); ++i) {
    const auto f = static_cast<LiveFault>(i);
    EXPECT_EQ(parseLiveFault(toString(f)), f);
  }
  EXPECT_EQ(parseLiveFault("low_confidence"), std::nullopt);
  EXPECT_EQ(parseLiveFault("bus_off"), LiveFault::kBusOff);
}

TEST(LiveRobot, SimulatedTimeRunsAtKWithTheWorld) {
  // GIVEN a running robot at K = 10
  std::unique_ptr<LiveRobot> robot = startRobot(smallScenario(), 10.0);
  ASSERT_TRUE(robot);
  const std::int64_t sim0 = robot->clock().nowNs();
  const double wall0 = wallS();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double ratio =
      static_cast<double>(robot->clock().nowNs() - sim0) * 1e-9 / (wallS() - wall0);
  // THEN simulated time runs at K (the world keeps up on this small scene), and the world
  // has stepped about as far
  EXPECT_GT(ratio, 8.0);
  EXPECT_LE(ratio, 10.1);
  const LiveTruth t = robot->truth();
  EXPECT_GT(t.timestamp_ns, sim0);
  EXPECT_LE(t.timestamp_ns, robot->clock().nowNs());
  EXPECT_GT(robot->stats().ticks, 2000u);
}

TEST(LiveRobot, AtHighSpeedTheDataStaysFreshInSimulatedTime) {
  // GIVEN K = 50 (the world wakes every 0.2 ms of wall time to keep its 10 ms bound)
  const Scenario s = smallScenario(3.0);
  std::unique_ptr<LiveRobot> robot = startRobot(s, 50.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return host.heartbeats.load() > 0; }));
  const std::uint64_t stale = host.stale_polls.load();
  // WHEN it drives for 3 s of simulated time
  host.command(0.25);
  simSleep(*robot, 3.0);
  host.command(0.0);
  host.stop();
  // THEN the receiver never found the encoders or the heartbeat stale (50 ms, 300 ms)
  EXPECT_EQ(host.stale_polls.load(), stale);
  EXPECT_GT(host.samples.load(), 250u);
  EXPECT_EQ(host.future_stamps.load(), 0u);
}

TEST(LiveRobot, WhenTheWorldCannotKeepUpTheClockSlowsWithIt) {
  // GIVEN K = 100 with full-size frames: 3000 renders per wall second, more than a core does
  Scenario s = smallScenario(3.0);
  s.camera.width = 640;
  s.camera.height = 480;
  std::unique_ptr<LiveRobot> robot = startRobot(s, 100.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  Capture capture(*robot);
  host.start();
  capture.start();
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return host.samples.load() > 5; }));
  // WHEN the daemon's threads drive 0.25 m/s for 1 s of simulated time
  const std::int64_t sim0 = robot->clock().nowNs();
  const double wall0 = wallS();
  const double x0 = robot->truth().pose.x_m;
  host.command(0.25);
  simSleep(*robot, 1.0);
  host.command(0.0);
  const double ratio =
      static_cast<double>(robot->clock().nowNs() - sim0) * 1e-9 / (wallS() - wall0);
  ASSERT_TRUE(simWaitFor(*robot, 2.0, [&] { return !robot->truth().moving; }));
  host.stop();
  capture.stop();
  // THEN simulated time ran slower than K (the clock held back to the world, counted) ...
  EXPECT_LT(ratio, 80.0) << "ratio " << ratio;
  EXPECT_GT(robot->holdBackNs(), 0);
  // ... but the physics, the odometry and the timestamps all still agree in simulated time.
  // (The distance depends on when the host thread's commands start and stop in wall time: at
  // K = 100 a millisecond of scheduling delay is 2.5 cm, more under ThreadSanitizer.)
  EXPECT_NEAR(robot->truth().pose.x_m - x0, 0.25, 0.08);
  EXPECT_EQ(host.future_stamps.load(), 0u);
  EXPECT_EQ(host.backwards_stamps.load(), 0u);
  EXPECT_EQ(capture.future_stamps.load(), 0u);
  EXPECT_EQ(capture.out_of_order.load(), 0u);
  EXPECT_GT(capture.frames.load(), 10u);
}

TEST(LiveRobot, ReaderAndWriterThreadsDriveTheCommandedDistance) {
  // GIVEN the daemon's CAN receive thread and 50 Hz command loop on the robot's bus
  const Scenario s = smallScenario();
  std::unique_ptr<LiveRobot> robot = startRobot(s, 5.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return host.samples.load() > 5; }));
  const double x0 = robot->truth().pose.x_m;
  const double d0 = host.distance_m.load();
  // WHEN it commands 0.25 m/s for 2 s, then zero
  host.command(0.25);
  simSleep(*robot, 2.0);
  host.command(0.0);
  ASSERT_TRUE(simWaitFor(*robot, 2.0, [&] { return !robot->truth().moving; }));
  simSleep(*robot, 0.1);
  // THEN the robot drove 0.5 m (ramps and lags cancel out to a few cm), straight
  const LiveTruth t = robot->truth();
  EXPECT_NEAR(t.pose.x_m - x0, 0.5, 0.04);
  EXPECT_NEAR(t.pose.y_m, 0.0, 1e-3);
  // AND the odometry it read agrees with the truth
  EXPECT_NEAR(host.distance_m.load() - d0, t.pose.x_m - x0, 0.01);
  // AND its own set-points never came back as another commander's
  EXPECT_EQ(host.observed_setpoints.load(), 0u);
  EXPECT_GT(host.heartbeats.load(), 20u);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kOk));
  EXPECT_GT(robot->stats().can_from_host, 100u);
  EXPECT_EQ(host.writes_failed.load(), 0u);
  // AND no frame was stamped after the clock's now, nor out of order
  EXPECT_EQ(host.future_stamps.load(), 0u);
  EXPECT_EQ(host.backwards_stamps.load(), 0u);
  host.stop();
}

TEST(LiveRobot, TheOperatorDrivesTheRouteWhileTeaching) {
  // GIVEN the daemon's threads, its command loop sending zero (it does not drive in teach)
  const Scenario s = smallScenario(1.0);
  std::unique_ptr<LiveRobot> robot = startRobot(s, 10.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return host.samples.load() > 5; }));
  EXPECT_FALSE(robot->truth().have_taught_path);
  // WHEN the daemon enters teaching
  ASSERT_FALSE(robot->setTeaching(true));
  // THEN the operator drives the 1 m route and stops at its end
  ASSERT_TRUE(simWaitFor(*robot, 15.0, [&] { return robot->truth().operator_done; }));
  const LiveTruth t = robot->truth();
  EXPECT_TRUE(t.teaching);
  EXPECT_TRUE(t.have_taught_path);
  EXPECT_FALSE(t.moving);
  EXPECT_NEAR(t.pose.x_m, 1.0, 0.02);
  EXPECT_NEAR(t.taught_length_m, 1.0, 0.03);
  // AND the truth against the path just taught is zero at its end
  EXPECT_NEAR(t.lateral_error_m, 0.0, 1e-3);
  EXPECT_NEAR(t.heading_error_deg, 0.0, 0.1);
  EXPECT_NEAR(t.along_track_error_m, 0.0, 0.01);
  // AND the daemon saw the operator's set-points on the bus (another commander), the robot
  // moved as its odometry says, and its own zero set-points were overridden
  EXPECT_GT(host.observed_setpoints.load(), 100u);
  EXPECT_NEAR(host.distance_m.load(), t.pose.x_m, 0.02);
  EXPECT_GT(robot->stats().host_setpoints_overridden, 50u);
  EXPECT_GT(robot->stats().operator_setpoints, 100u);
  // WHEN teaching ends THEN the operator lets go and the daemon's set-points count again
  ASSERT_FALSE(robot->setTeaching(false));
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return !robot->truth().teaching; }));
  const std::uint64_t observed = host.observed_setpoints.load();
  host.command(0.2);
  ASSERT_TRUE(simWaitFor(*robot, 2.0, [&] { return robot->truth().moving; }));
  simSleep(*robot, 0.2);
  EXPECT_LE(host.observed_setpoints.load(), observed + 1);  // at most the operator's release
  EXPECT_TRUE(robot->truth().operator_done);
  host.stop();
}

TEST(LiveRobot, TheLiveTeachMatchesDivsSimsTeach) {
  // GIVEN the same scenario taught by divs-sim's lockstep closed loop and by the live robot
  const Scenario s = smallScenario(2.0);
  std::string error;
  const std::optional<World> world = ClosedLoop::makeWorld(s, &error);
  ASSERT_TRUE(world) << error;
  const std::optional<TeachResult> lockstep = ClosedLoop::teach(s, *world, {}, &error);
  ASSERT_TRUE(lockstep) << error;
  std::unique_ptr<LiveRobot> robot = startRobot(s, 10.0);
  ASSERT_TRUE(robot);
  ASSERT_FALSE(robot->setTeaching(true));
  ASSERT_TRUE(simWaitFor(*robot, 30.0, [&] { return robot->truth().operator_done; }));
  // THEN the same operator and physics drove the same path: start, length and end agree
  const LiveTruth t = robot->truth();
  EXPECT_NEAR(t.taught_start.x_m, lockstep->start_pose.x_m, 1e-3);
  EXPECT_NEAR(t.taught_start.y_m, lockstep->start_pose.y_m, 1e-3);
  EXPECT_NEAR(t.taught_length_m, lockstep->true_arc_m.back(), 0.01);
  EXPECT_NEAR(t.pose.x_m, lockstep->true_path.back().x_m, 0.01);
  EXPECT_NEAR(t.pose.y_m, lockstep->true_path.back().y_m, 1e-3);
  EXPECT_NEAR(t.pose.theta_rad, lockstep->true_path.back().theta_rad, 1e-3);
}

TEST(LiveRobot, CameraFramesArriveAtTheFrameRate) {
  // GIVEN the capture thread on the camera, the world at K = 1: a frame every 33 ms of wall
  // time (at K = 5, every 6.7 ms, one preemption of the capture thread on a loaded machine
  // dropped a frame in a clean-clone CI rehearsal)
  std::unique_ptr<LiveRobot> robot = startRobot(smallScenario(), 1.0);
  ASSERT_TRUE(robot);
  Capture capture(*robot);
  EXPECT_EQ(robot->camera().width(), 160);
  EXPECT_EQ(robot->camera().height(), 120);
  capture.start();
  // WHEN 2 s of simulated time pass
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return capture.frames.load() > 0; }));
  const std::uint64_t f0 = capture.frames.load();
  simSleep(*robot, 2.0);
  const std::uint64_t frames = capture.frames.load() - f0;
  capture.stop();
  // THEN about 60 frames arrived, 1/30 s apart (to the 1 ms world step), in order, with
  // timestamps never after the clock's now, and real pictures (not flat)
  EXPECT_NEAR(static_cast<double>(frames), 60.0, 3.0);
  EXPECT_GE(capture.min_gap_ns.load(), 32'000'000);
  EXPECT_LE(capture.max_gap_ns.load(), 35'000'000);
  EXPECT_EQ(capture.out_of_order.load(), 0u);
  EXPECT_EQ(capture.future_stamps.load(), 0u);
  EXPECT_EQ(capture.flat_frames.load(), 0u);
  EXPECT_EQ(capture.size_mismatch.load(), 0);
  EXPECT_EQ(robot->stats().frames_dropped, 0u);
}

TEST(LiveRobot, CameraReadTimesOutInSimulatedTimeAndRefusesWhenInactive) {
  std::unique_ptr<LiveRobot> robot = startRobot(smallScenario(), 10.0);
  ASSERT_TRUE(robot);
  hw::CameraFrame frame{};
  EXPECT_EQ(robot->camera().read(frame, 0), hw::Status::kError);  // not configured
  ASSERT_EQ(robot->camera().configure(), hw::Status::kOk);
  ASSERT_EQ(robot->camera().activate(), hw::Status::kOk);
  ASSERT_FALSE(robot->injectFault(LiveFault::kCameraStale, 10.0));
  simSleep(*robot, 0.05);
  // 300 ms of simulated time at K = 10: about 30 ms of wall time
  const std::int64_t sim0 = robot->clock().nowNs();
  const double wall0 = wallS();
  hw::Status status = hw::Status::kOk;
  while (status == hw::Status::kOk) {  // anything rendered before the fault acted
    status = robot->camera().read(frame, 300);
  }
  EXPECT_EQ(status, hw::Status::kTimeout);
  EXPECT_GE(robot->clock().nowNs() - sim0, 300'000'000);
  EXPECT_LT(wallS() - wall0, 0.3);
  EXPECT_EQ(robot->camera().deactivate(), hw::Status::kOk);
  EXPECT_EQ(robot->camera().read(frame, 0), hw::Status::kError);
}

TEST(LiveRobot, CameraFaultsStopOrBlankTheFramesThenEnd) {
  std::unique_ptr<LiveRobot> robot = startRobot(smallScenario(), 5.0);
  ASSERT_TRUE(robot);
  Capture capture(*robot);
  capture.start();
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return capture.frames.load() > 2; }));

  // camera_stale: no frames for 0.5 s, then frames again
  ASSERT_FALSE(robot->injectFault(LiveFault::kCameraStale, 0.5));
  simSleep(*robot, 0.1);
  EXPECT_TRUE(faultBit(robot->truth(), LiveFault::kCameraStale));
  const std::uint64_t during = capture.frames.load();
  simSleep(*robot, 0.3);
  EXPECT_EQ(capture.frames.load(), during);
  simSleep(*robot, 0.3);
  EXPECT_GT(capture.frames.load(), during);
  EXPECT_FALSE(faultBit(robot->truth(), LiveFault::kCameraStale));
  EXPECT_GE(capture.max_gap_ns.load(), 450'000'000);

  // camera_blank: black frames for 0.5 s, then pictures again
  EXPECT_EQ(capture.blank_frames.load(), 0u);
  ASSERT_FALSE(robot->injectFault(LiveFault::kCameraBlank, 0.5));
  simSleep(*robot, 0.3);
  EXPECT_TRUE(faultBit(robot->truth(), LiveFault::kCameraBlank));
  EXPECT_GE(capture.blank_frames.load(), 5u);
  simSleep(*robot, 0.4);
  const std::uint64_t blanks = capture.blank_frames.load();
  const std::uint64_t frames = capture.frames.load();
  simSleep(*robot, 0.3);
  EXPECT_EQ(capture.blank_frames.load(), blanks);
  EXPECT_GT(capture.frames.load(), frames + 5);
  EXPECT_LE(blanks, 17u);  // 0.5 s at 30 fps, and a frame either side
  capture.stop();
}

TEST(LiveRobot, OdometryStaleStopsEncoderReportsNotHeartbeats) {
  const Scenario s = smallScenario();
  std::unique_ptr<LiveRobot> robot = startRobot(s, 5.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return host.samples.load() > 5; }));
  ASSERT_FALSE(robot->injectFault(LiveFault::kOdometryStale, 0.6));
  simSleep(*robot, 0.1);
  const std::uint64_t encoders = host.encoder_positions.load();
  const std::uint64_t heartbeats = host.heartbeats.load();
  simSleep(*robot, 0.35);
  EXPECT_EQ(host.encoder_positions.load(), encoders);
  EXPECT_GE(host.heartbeats.load(), heartbeats + 2);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kEncoderLost));
  simSleep(*robot, 0.4);
  EXPECT_GT(host.encoder_positions.load(), encoders + 10);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kOk));
  host.stop();
}

TEST(LiveRobot, HeartbeatLostSilencesTheFirmwareAndItsDeadmanStopsTheWheels) {
  const Scenario s = smallScenario(3.0);
  std::unique_ptr<LiveRobot> robot = startRobot(s, 5.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  host.command(0.2);
  ASSERT_TRUE(
      simWaitFor(*robot, 1.0, [&] { return robot->truth().moving && host.heartbeats.load() > 0; }));
  // WHEN the firmware falls silent, and the command loop stops sending (as a daemon that
  // lost the heartbeat might not: then the firmware obeys it still)
  ASSERT_FALSE(robot->injectFault(LiveFault::kHeartbeatLost, 1.5));
  host.sending(false);
  simSleep(*robot, 0.05);
  const std::uint64_t heartbeats = host.heartbeats.load();
  const std::uint64_t encoders = host.encoder_positions.load();
  // THEN the deadman (0.2 s, then the ramp and the speed loop's lag) stops the wheels
  EXPECT_TRUE(simWaitFor(*robot, 1.2, [&] { return !robot->truth().moving; }));
  // AND nothing arrived meanwhile: the link is lost
  EXPECT_EQ(host.heartbeats.load(), heartbeats);
  EXPECT_EQ(host.encoder_positions.load(), encoders);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kHeartbeatLost));
  EXPECT_TRUE(faultBit(robot->truth(), LiveFault::kHeartbeatLost));
  // AND after the fault traffic resumes
  ASSERT_TRUE(simWaitFor(*robot, 1.6,
                         [&] { return !faultBit(robot->truth(), LiveFault::kHeartbeatLost); }));
  simSleep(*robot, 0.2);
  EXPECT_GT(host.heartbeats.load(), heartbeats);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kOk));
  host.stop();
}

TEST(LiveRobot, BusOffSendsAnErrorFrameFailsWritesThenRestarts) {
  const Scenario s = smallScenario(3.0);
  std::unique_ptr<LiveRobot> robot = startRobot(s, 5.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  host.command(0.2);
  ASSERT_TRUE(
      simWaitFor(*robot, 1.0, [&] { return robot->truth().moving && host.heartbeats.load() > 0; }));
  ASSERT_EQ(host.error_frames.load(), 0u);
  // WHEN the host's controller goes bus-off for 1 s
  ASSERT_FALSE(robot->injectFault(LiveFault::kBusOff, 1.5));
  ASSERT_TRUE(simWaitFor(*robot, 0.2, [&] { return host.error_frames.load() >= 1; }));
  // THEN the receiver sees bus-off, writes fail, nothing is delivered
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kBusOff));
  simSleep(*robot, 0.05);
  const std::uint64_t failed = host.writes_failed.load();
  const std::uint64_t heartbeats = host.heartbeats.load();
  const std::uint64_t encoders = host.encoder_positions.load();
  simSleep(*robot, 0.5);
  EXPECT_GE(host.writes_failed.load(), failed + 20);
  EXPECT_EQ(host.heartbeats.load(), heartbeats);
  EXPECT_EQ(host.encoder_positions.load(), encoders);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kBusOff));
  // AND the firmware, no longer hearing the host, stops the wheels (deadman)
  EXPECT_TRUE(simWaitFor(*robot, 0.8, [&] { return !robot->truth().moving; }));
  EXPECT_EQ(host.heartbeats.load(), heartbeats);
  // WHEN it restarts THEN a restart error frame comes, traffic resumes, writes work again
  ASSERT_TRUE(
      simWaitFor(*robot, 1.5, [&] { return !faultBit(robot->truth(), LiveFault::kBusOff); }));
  simSleep(*robot, 0.2);
  EXPECT_EQ(host.error_frames.load(), 2u);
  EXPECT_GT(host.heartbeats.load(), heartbeats);
  EXPECT_EQ(host.health.load(), static_cast<int>(hw::MotorControllerHealth::kOk));
  const std::uint64_t ok = host.writes_ok.load();
  simSleep(*robot, 0.2);
  EXPECT_GT(host.writes_ok.load(), ok + 5);
  EXPECT_TRUE(robot->truth().moving);  // the command loop's set-points drive it again
  host.stop();
}

TEST(LiveRobot, PlaceIsRelativeToTheTaughtStartAndRefusedWhileMoving) {
  const Scenario s = smallScenario(1.0);
  std::unique_ptr<LiveRobot> robot = startRobot(s, 10.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  host.start();
  // GIVEN nothing taught: refused
  const std::optional<std::string> before = robot->place(5.0, 0.25);
  ASSERT_TRUE(before);
  EXPECT_NE(before->find("nothing was taught"), std::string::npos) << *before;
  // WHEN a teach runs: refused while teaching
  ASSERT_FALSE(robot->setTeaching(true));
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return robot->truth().moving; }));
  const std::optional<std::string> teaching = robot->place(5.0, 0.25);
  ASSERT_TRUE(teaching);
  EXPECT_NE(teaching->find("teaching"), std::string::npos) << *teaching;
  ASSERT_TRUE(simWaitFor(*robot, 15.0, [&] { return robot->truth().operator_done; }));
  ASSERT_FALSE(robot->setTeaching(false));
  // AND refused while the robot moves
  host.command(0.2);
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return robot->truth().moving; }));
  const std::optional<std::string> moving = robot->place(5.0, 0.25);
  ASSERT_TRUE(moving);
  EXPECT_NE(moving->find("moves"), std::string::npos) << *moving;
  host.command(0.0);
  ASSERT_TRUE(simWaitFor(*robot, 2.0, [&] { return !robot->truth().moving; }));
  // THEN once stopped, the robot goes to the offsets from the taught start
  const std::optional<std::string> placed = robot->place(5.0, 0.25);
  ASSERT_FALSE(placed) << *placed;
  const LiveTruth t = robot->truth();
  const msg::Pose2 expected =
      nav::compose(t.taught_start, msg::Pose2{0.0, 0.25, 5.0 * core::kRadPerDeg});
  EXPECT_NEAR(t.pose.x_m, expected.x_m, 1e-5);  // the wheels still creep below 1e-3 rad/s
  EXPECT_NEAR(t.pose.y_m, expected.y_m, 1e-5);
  EXPECT_NEAR(t.pose.theta_rad, expected.theta_rad, 1e-5);
  // AND the truth reads the offsets back: 0.25 m left, 5° left, the whole route to go
  EXPECT_NEAR(t.lateral_error_m, 0.25, 0.005);
  EXPECT_NEAR(t.heading_error_deg, 5.0, 0.1);
  EXPECT_NEAR(t.along_track_error_m, -t.taught_length_m, 0.01);
  host.stop();
}

TEST(LiveRobot, ButtonPressesAreDebouncedShortAndLong) {
  std::unique_ptr<LiveRobot> robot = startRobot(smallScenario(), 10.0);
  ASSERT_TRUE(robot);
  hw::Button& button = robot->button();
  hw::ButtonEvent event;
  ASSERT_EQ(button.configure(), hw::Status::kOk);
  ASSERT_EQ(button.activate(), hw::Status::kOk);
  EXPECT_EQ(button.read(event, 50), hw::Status::kTimeout);
  // WHEN pressed briefly THEN a short press of 0.2 s is read
  const std::int64_t t0 = robot->clock().nowNs();
  ASSERT_TRUE(robot->pressButton(false));
  EXPECT_FALSE(robot->pressButton(true));  // the first has not ended
  ASSERT_EQ(button.read(event, 1000), hw::Status::kOk);
  EXPECT_EQ(event.press, hw::ButtonPress::kShort);
  EXPECT_NEAR(static_cast<double>(event.duration_ns) * 1e-9, 0.2, 0.002);
  EXPECT_GE(event.timestamp_ns, t0);
  EXPECT_LE(event.timestamp_ns, t0 + 5'000'000);
  // WHEN held THEN a long press of 2.5 s
  ASSERT_TRUE(simWaitFor(*robot, 1.0, [&] { return robot->pressButton(true); }));
  ASSERT_EQ(button.read(event, 4000), hw::Status::kOk);
  EXPECT_EQ(event.press, hw::ButtonPress::kLong);
  EXPECT_NEAR(static_cast<double>(event.duration_ns) * 1e-9, 2.5, 0.002);
  EXPECT_EQ(robot->stats().button_presses, 2u);
}

TEST(LiveRobot, ReadersWakeWithinAMillisecondOfTheWorld) {
  // The bus reader blocks on the futex; heartbeats and encoder frames come every 10 ms of
  // simulated time at K = 1: each read returns well before its 100 ms timeout.
  const Scenario s = smallScenario();
  std::unique_ptr<LiveRobot> robot = startRobot(s, 1.0);
  ASSERT_TRUE(robot);
  hw::CanBus& bus = robot->bus();
  ASSERT_EQ(bus.configure(), hw::Status::kOk);
  ASSERT_EQ(bus.activate(), hw::Status::kOk);
  hw::CanFrame frame;
  std::vector<double> delays_ms;
  delays_ms.reserve(1000);
  const double end = wallS() + 0.3;
  while (wallS() < end) {
    ASSERT_EQ(bus.read(frame, 100), hw::Status::kOk);
    // How long after its (simulated = wall at K = 1) send time the reader had it.
    delays_ms.push_back(static_cast<double>(robot->clock().nowNs() - frame.timestamp_ns) * 1e-6);
  }
  EXPECT_GT(delays_ms.size(), 40U);
  // The world step (1 ms) plus its wake-up. The median, not the worst: on a loaded machine (or
  // under TSan) any thread may be preempted for tens of milliseconds now and then, while a
  // reader that polled instead of waking would be late by half its period on most frames.
  std::sort(delays_ms.begin(), delays_ms.end());
  EXPECT_LT(delays_ms[delays_ms.size() / 2], 3.0);
}

}  // namespace
}  // namespace divsnav::sim
