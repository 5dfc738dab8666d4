// The whole daemon, threaded, on the simulated robot: a teach and a replay driven through
// divsctl, while a counting operator new counts what the real-time threads (capture, CAN
// receive, estimation, command loop, button) allocate after start-up. It must be nothing.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <thread>

#include "divsd_process.h"
#include "divsnav/daemon/daemon.h"
#include "realtime.h"
#include "sim_robot_devices.h"

namespace {

std::atomic<bool> g_armed{false};
std::atomic<std::uint64_t> g_realtime_allocations{0};

void count() {
  if (g_armed.load(std::memory_order_relaxed) && divsnav::daemon::isRealtimeThread()) {
    g_realtime_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace

// Replaces the global allocation functions of this executable (the daemon's code included).
void* operator new(std::size_t size) {
  count();
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  count();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  count();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  count();
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<std::size_t>(align), size == 0 ? 1 : size) != 0) {
    throw std::bad_alloc();
  }
  return p;
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return operator new(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace divsnav::daemon {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

TEST(DaemonAllocations, TheCounterSeesRealtimeThreadAllocations) {
  g_armed = true;
  const std::uint64_t before = g_realtime_allocations.load();
  std::thread t([] {
    markRealtimeThread();
    auto* v = new std::vector<int>(100);
    delete v;
  });
  t.join();
  g_armed = false;
  EXPECT_GE(g_realtime_allocations.load() - before, 1U);
}

TEST(DaemonAllocations, AWholeTeachAndReplayAllocateNothingOnTheRealtimeThreads) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("divsd-alloc-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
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
  const DaemonPaths paths = resolvePaths(options, [](const char*) -> const char* { return nullptr; });
  Daemon daemon(settings, paths, robot->devices());
  ASSERT_EQ(daemon.start(), std::nullopt);
  std::thread control([&daemon] { (void)daemon.run(); });

  test::DivsdProcess client(dir);  // divsctl only: no divsd process is started
  ASSERT_TRUE(client.waitFor([](const json& s) { return s["mode"] == "idle"; }, 20s));
  std::this_thread::sleep_for(1s);  // the devices are up, every loop has turned
  const std::uint64_t base = g_realtime_allocations.load();
  g_armed = true;

  ASSERT_EQ(client.ctl({"sim", "button", "short"}).exit_code, 0);
  ASSERT_TRUE(client.waitFor([](const json& s) { return s["mode"] == "teaching"; }, 10s));
  ASSERT_TRUE(client.waitFor(
      [](const json& s) { return s["sim"]["operator_done"] == true; }, 120s));
  ASSERT_EQ(client.ctl({"teach", "stop"}).exit_code, 0);
  ASSERT_EQ(client.ctl({"sim", "place", "--heading-deg", "3", "--lateral-m", "0"}).exit_code, 0);
  ASSERT_EQ(client.ctl({"replay", "start", "latest"}).exit_code, 0);
  ASSERT_TRUE(client.waitFor([](const json& s) { return s["mode"] == "replaying"; }, 10s));
  const auto done = client.waitFor([](const json& s) { return s["mode"] == "idle"; }, 120s);
  ASSERT_TRUE(done);
  EXPECT_GT((*done)["loop"]["capture_to_command_count"].get<int>(), 50);

  g_armed = false;
  daemon.requestStop();
  control.join();
  EXPECT_EQ(g_realtime_allocations.load() - base, 0U);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace divsnav::daemon
