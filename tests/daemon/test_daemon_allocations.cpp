// The whole daemon, threaded, on the simulated robot: a teach and a replay driven through
// divsctl, while the counting operator new (tests/support) counts what the real-time threads
// (capture, CAN receive, estimation, command loop, button) allocate after start-up. It must be
// nothing.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "allocation_counter.h"
#include "divsd_process.h"
#include "divsnav/daemon/daemon.h"
#include "realtime.h"
#include "scratch_dir.h"
#include "sim_robot_devices.h"

namespace divsnav::daemon {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

TEST(DaemonAllocations, TheCounterSeesRealtimeThreadAllocations) {
  test::setAllocationFilter(&isRealtimeThread);
  const std::uint64_t before = test::filteredAllocations();
  auto* here = new std::vector<int>(100);  // not a real-time thread: not counted
  delete here;
  EXPECT_EQ(test::filteredAllocations(), before);
  std::thread t([] {
    markRealtimeThread();
    auto* v = new std::vector<int>(100);
    delete v;
  });
  t.join();
  test::setAllocationFilter(nullptr);
  EXPECT_GE(test::filteredAllocations() - before, 1U);
}

TEST(DaemonAllocations, AWholeTeachAndReplayAllocateNothingOnTheRealtimeThreads) {
  const test::ScratchDir dir("divsd-alloc");
  DaemonSettings settings;
  settings.realtime.enabled = false;  // scheduling does not change what is allocated
  std::string error;
  std::optional<SimRobotDevices> robot = makeSimRobotDevices(
      std::string(DIVSNAV_SOURCE_DIR) + "/tests/daemon/scenarios/short_corridor.toml", 4.0,
      settings, &error);
  ASSERT_TRUE(robot) << error;
  PathOptions options;
  options.state_dir = dir.string();
  options.runtime_dir = dir.string();
  options.logs_dir = dir.string();
  const DaemonPaths paths =
      resolvePaths(options, [](const char*) -> const char* { return nullptr; });
  Daemon daemon(settings, paths, robot->devices());
  ASSERT_EQ(daemon.start(), std::nullopt);
  std::thread control([&daemon] { (void)daemon.run(); });
  struct Join {  // on every exit from the test, a failed assertion included
    Daemon& daemon;
    std::thread& thread;
    ~Join() {
      daemon.requestStop();
      thread.join();
    }
  } join{daemon, control};

  test::DivsdProcess client(dir);  // divsctl only: no divsd process is started
  ASSERT_TRUE(client.waitFor([](const json& s) { return s["mode"] == "idle"; }, 20s));
  std::this_thread::sleep_for(1s);  // the devices are up, every loop has turned
  test::setAllocationFilter(&isRealtimeThread);
  const std::uint64_t base = test::filteredAllocations();

  ASSERT_EQ(client.ctl({"sim", "button", "short"}).exit_code, 0);
  ASSERT_TRUE(client.waitFor([](const json& s) { return s["mode"] == "teaching"; }, 10s));
  ASSERT_TRUE(
      client.waitFor([](const json& s) { return s["sim"]["operator_done"] == true; }, 120s));
  const test::CommandResult stopped = client.ctl({"teach", "stop"});
  ASSERT_EQ(stopped.exit_code, 0) << stopped.err;
  ASSERT_EQ(client.ctl({"sim", "place", "--heading-deg", "3", "--lateral-m", "0"}).exit_code, 0);
  ASSERT_EQ(client.ctl({"replay", "start", "latest"}).exit_code, 0);
  ASSERT_TRUE(client.waitFor([](const json& s) { return s["mode"] == "replaying"; }, 10s));
  const auto done = client.waitFor([](const json& s) { return s["mode"] == "idle"; }, 120s);
  ASSERT_TRUE(done);
  EXPECT_GT((*done)["loop"]["capture_to_command_count"].get<int>(), 50);
  // The flight recorder's queues were fed from those threads all along (thumbnails, vectors,
  // CAN frames, commands): their pushes are part of what was counted.
  ASSERT_TRUE((*done)["log"].is_object()) << done->dump();
  EXPECT_GT((*done)["log"]["messages"].get<double>(), 1000.0) << done->dump();

  const std::uint64_t during = test::filteredAllocations() - base;
  test::setAllocationFilter(nullptr);
  EXPECT_EQ(during, 0U) << "allocations on the real-time threads during the teach and replay";
}

}  // namespace
}  // namespace divsnav::daemon
