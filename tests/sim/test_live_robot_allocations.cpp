// The live robot's world thread and backends allocate nothing once started: counted over a
// teach, faults, button presses, a placement and camera, bus and button traffic on the
// daemon's threads. Its own executable: it links the counting operator new (tests/support).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "allocation_counter.h"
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

TEST(LiveRobotAllocations, NoneAfterStart) {
  // GIVEN a started robot with the daemon's reader, writer, capture and button threads
  const Scenario s = smallScenario(1.0);
  std::unique_ptr<LiveRobot> robot = startRobot(s, 10.0);
  ASSERT_TRUE(robot);
  Host host(*robot, s.robot.geometry);
  Capture capture(*robot);
  ASSERT_EQ(robot->button().configure(), hw::Status::kOk);
  ASSERT_EQ(robot->button().activate(), hw::Status::kOk);
  std::atomic<bool> stop{false};
  std::atomic<int> presses{0};
  host.start();
  capture.start();
  std::thread button([&] {
    hw::ButtonEvent event;
    while (!stop.load()) {
      if (robot->button().read(event, 50) == hw::Status::kOk) {
        presses.fetch_add(1);
      }
    }
  });
  ASSERT_TRUE(simWaitFor(*robot, 1.0,
                         [&] { return host.samples.load() > 5 && capture.frames.load() > 2; }));

  // WHEN the robot teaches, shows every fault, has its button pressed and is placed
  const std::uint64_t before = divsnav::test::allocations();
  bool ok = !robot->setTeaching(true);
  ok = ok && simWaitFor(*robot, 15.0, [&] { return robot->truth().operator_done; });
  ok = ok && !robot->setTeaching(false);
  ok = ok && robot->pressButton(false);
  for (int i = 0; i < static_cast<int>(LiveFault::kCount); ++i) {
    ok = ok && !robot->injectFault(static_cast<LiveFault>(i), 0.3);
    simSleep(*robot, 0.4);
  }
  ok = ok && simWaitFor(*robot, 1.0, [&] { return !robot->truth().moving; });
  ok = ok && !robot->place(2.0, 0.1);
  host.command(0.2);
  simSleep(*robot, 0.5);
  const std::uint64_t allocations = divsnav::test::allocations() - before;

  stop.store(true);
  button.join();
  capture.stop();
  host.stop();
  ASSERT_TRUE(ok);
  // THEN all of it ran (frames, odometry, the press) and nothing was allocated
  EXPECT_EQ(presses.load(), 1);
  EXPECT_GT(capture.frames.load(), 100u);
  EXPECT_GT(capture.blank_frames.load(), 3u);
  EXPECT_GT(host.error_frames.load(), 1u);
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace divsnav::sim
