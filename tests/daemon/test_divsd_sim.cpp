// divsd --sim end to end, through divsctl: teach with the simulated button, replay from an
// offset, the faults, a crash during a teach, and divsctl's refusals.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "control_test_client.h"
#include "divsd_process.h"
#include "divsnav/daemon/control_protocol.h"
#include "divsnav/daemon/route_file.h"
#include "divsnav/nav/start_view.h"
#include "flight_log_check.h"
#include "request_fuzzer.h"
#include "scratch_dir.h"

namespace divsnav::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

// The regular files directly in the temporary directory.
std::set<std::filesystem::path> temporaryFiles() {
  std::set<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::temp_directory_path(), ec)) {
    if (entry.is_regular_file(ec)) {
      files.insert(entry.path());
    }
  }
  return files;
}

std::string scenario(const char* name) {
  return std::string(DIVSNAV_SOURCE_DIR) + "/" + name;
}

constexpr const char* kSpeed = "4";

std::string readBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// Starts \a d on the short corridor with the configuration \a toml, written to DIR/\a file
/// first (\a dir: \a d's directory).
bool startWithConfig(DivsdProcess& d, const std::filesystem::path& dir, const char* file,
                     const char* toml) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path config = dir / file;
  std::ofstream(config) << toml;
  return d.start({"--config", config.string(), "--sim",
                  scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed});
}

/// Teaches the scenario's route with the simulated button and stops it with divsctl once the
/// simulated operator is done. \return the route's name.
std::string teach(DivsdProcess& d, double min_length_m = 3.5) {
  EXPECT_EQ(d.ctl({"sim", "button", "short"}).exit_code, 0);
  EXPECT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "teaching"; }, 10s)) << d.log();
  const auto done = d.waitFor(
      [](const json& s) { return s.contains("sim") && s["sim"]["operator_done"] == true; }, 120s);
  EXPECT_TRUE(done) << d.log();
  const CommandResult stop = d.ctl({"teach", "stop"});
  EXPECT_EQ(stop.exit_code, 0) << stop.err;
  const CommandResult list = d.ctl({"routes", "list", "--json"});
  EXPECT_EQ(list.exit_code, 0) << list.err;
  const json routes = json::parse(list.out, nullptr, false);
  EXPECT_TRUE(routes.is_array() && routes.size() == 1) << list.out;
  if (!routes.is_array() || routes.empty()) {
    return "";
  }
  EXPECT_EQ(routes[0]["complete"], true);
  EXPECT_GT(routes[0]["length_m"].get<double>(), min_length_m);
  return routes[0]["name"].get<std::string>();
}

/// Places the robot relative to the route's start; retried while the wheels still turn (the
/// simulated robot refuses to be moved then).
void place(DivsdProcess& d, double heading_deg, double lateral_m) {
  CommandResult r;
  for (int i = 0; i < 50; ++i) {
    r = d.ctl({"sim", "place", "--heading-deg", std::to_string(heading_deg), "--lateral-m",
               std::to_string(lateral_m)});
    if (r.exit_code == 0) {
      return;
    }
    std::this_thread::sleep_for(100ms);
  }
  ADD_FAILURE() << "sim place: " << r.err;
}

/// Replays the latest route from \a heading_deg / \a lateral_m off its start; \return the
/// final status.
json replay(DivsdProcess& d, double heading_deg, double lateral_m) {
  place(d, heading_deg, lateral_m);
  const CommandResult start = d.ctl({"replay", "start", "latest"});
  EXPECT_EQ(start.exit_code, 0) << start.err;
  EXPECT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "replaying"; }, 10s));
  const auto end =
      d.waitFor([](const json& s) { return s["mode"] == "idle" || s["mode"] == "fault"; }, 150s);
  EXPECT_TRUE(end) << d.log();
  return end.value_or(json::object());
}

TEST(DivsdSim, TeachesWithTheButtonAndReplaysAHeadingOffsetToTheEnd) {
  const ScratchDir dir("divsd-test-heading");
  DivsdProcess d(dir);
  ASSERT_TRUE(
      d.start({"--sim", scenario("config/scenarios/corridor_demo.toml"), "--sim-speed", kSpeed}))
      << d.log();
  const json idle = d.status();
  EXPECT_EQ(idle["mode"], "idle");
  EXPECT_TRUE(idle["route"].is_null());
  const std::string name = teach(d, 9.5);
  ASSERT_FALSE(name.empty());
  const json s = replay(d, 5.0, 0.0);
  EXPECT_EQ(s["mode"], "idle") << s.dump();
  EXPECT_DOUBLE_EQ(s["progress_m"].get<double>(), s["route_length_m"].get<double>());
  // divs-sim reaches 0.0004 m and −0.07° on this scenario; the daemon's threads must too.
  EXPECT_LT(std::abs(s["sim"]["lateral_error_m"].get<double>()), 0.05) << s.dump();
  EXPECT_LT(std::abs(s["sim"]["heading_error_deg"].get<double>()), 1.5) << s.dump();
  EXPECT_LT(std::abs(s["sim"]["along_track_error_m"].get<double>()), 0.25) << s.dump();
  // Wall-clock µs from the frame's arrival to the set-point that reflects its estimate: a sanity
  // bound that holds on a loaded machine and under the sanitizers (tools/measure-divsd gives
  // the figures).
  EXPECT_LT(s["loop"]["capture_to_command_p99_us"].get<double>(), 25'000.0) << s.dump();
  EXPECT_GT(s["loop"]["capture_to_command_count"].get<int>(), 100);
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(), 0) << d.log();
}

TEST(DivsdSim, ReplaysALateralOffset) {
  const ScratchDir dir("divsd-test-lateral");
  DivsdProcess d(dir);
  ASSERT_TRUE(
      d.start({"--sim", scenario("config/scenarios/parking_lateral.toml"), "--sim-speed", kSpeed}))
      << d.log();
  ASSERT_FALSE(teach(d, 9.5).empty());
  const json s = replay(d, 0.0, 0.25);
  EXPECT_EQ(s["mode"], "idle") << s.dump();
  // divs-sim ends this case 0.027 m and −0.13° off; through the daemon's threads the estimates
  // land at other moments of the drive, and the sideways case (the paper's hard one) spreads:
  // runs here ended between ≈ 0.01 and 0.104 m, up to 2.1° (issue 13's work). The bound is the
  // spread, not the target.
  EXPECT_LT(std::abs(s["sim"]["lateral_error_m"].get<double>()), 0.15) << s.dump();
  EXPECT_LT(std::abs(s["sim"]["heading_error_deg"].get<double>()), 3.0) << s.dump();
}

/// Each fault injected mid-replay: zero within 100 ms of its onset, `fault` with the kind,
/// then (auto recovery) `paused` once the device is back, and `resume` finishes the route.
TEST(DivsdSim, EveryFaultMidReplayStopsWithin100msAndRecovers) {
  const ScratchDir dir("divsd-test-faults");
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  ASSERT_FALSE(teach(d).empty());
  const std::array<std::pair<const char*, const char*>, 5> faults = {{
      {"camera_stale", "camera_stale"},
      {"odometry_stale", "odometry_stale"},
      {"heartbeat_lost", "heartbeat_lost"},
      {"bus_off", "bus_off"},
      {"camera_blank", "low_confidence"},
  }};
  for (const auto& [inject, kind] : faults) {
    SCOPED_TRACE(inject);
    place(d, 0.0, 0.0);
    const CommandResult start = d.ctl({"replay", "start", "latest"});
    ASSERT_EQ(start.exit_code, 0) << start.err;
    ASSERT_TRUE(d.waitFor(
        [](const json& s) { return s["mode"] == "replaying" && s["progress_m"] > 0.3; }, 30s));
    // camera_blank: the frames go black for longer than the low-confidence limit.
    const char* duration = std::string(inject) == "camera_blank" ? "5" : "1.5";
    ASSERT_EQ(d.ctl({"sim", "fault", inject, "--for", duration}).exit_code, 0);
    const auto fault = d.waitFor([](const json& s) { return s["mode"] == "fault"; }, 30s);
    ASSERT_TRUE(fault) << d.log();
    ASSERT_FALSE((*fault)["last_fault"].is_null());
    // The injected kind becomes active (a silent firmware also stops the encoder reports, whose
    // odometry_stale comes first: its limit is shorter).
    const std::string expected = kind;
    const auto active = d.waitFor(
        [&expected](const json& s) {
          for (const json& f : s["faults"]) {
            if (f["kind"] == expected) {
              return true;
            }
          }
          return false;
        },
        10s);
    ASSERT_TRUE(active) << d.status().dump();
    const auto zeroed = d.waitFor(
        [](const json& s) { return !s["last_fault"]["zero_command_after_ms"].is_null(); }, 5s);
    ASSERT_TRUE(zeroed);
    EXPECT_LE((*zeroed)["last_fault"]["zero_command_after_ms"].get<double>(), 100.0);
    EXPECT_GE((*zeroed)["last_fault"]["zero_command_after_ms"].get<double>(), 0.0);
    if (std::string(kind) == "low_confidence") {
      // Latched: recover on command once the frames are back, then resume.
      std::this_thread::sleep_for(2s);  // 8 s of simulated time: the frames are back
      const CommandResult recover = d.ctl({"recover"});
      ASSERT_EQ(recover.exit_code, 0) << recover.err;
    }
    const auto paused = d.waitFor([](const json& s) { return s["mode"] == "paused"; }, 30s);
    ASSERT_TRUE(paused) << "an interrupted replay waits in paused: " << d.log();
    EXPECT_EQ(d.ctl({"resume"}).exit_code, 0);
    ASSERT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "idle"; }, 120s)) << d.log();
  }
}

/// Issue 13, "start off the route, or refuse": `replay start` compares the camera's view with
/// the route's start view. Far off the start it refuses (exit 2, one line, the reason) and the
/// robot stays where it was put; at the start, and at the paper's grid offsets, it starts.
TEST(DivsdSim, ReplayStartRefusesARobotThatIsNotAtTheRoutesStart) {
  const ScratchDir dir("divsd-test-start-check");
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  const std::string name = teach(d);
  ASSERT_FALSE(name.empty());
  const CommandResult show = d.ctl({"routes", "show", name, "--json"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  EXPECT_EQ(json::parse(show.out)["start_view"], true) << show.out;
  struct Far {
    double heading_deg;
    double lateral_m;
  };
  for (const Far far :
       {Far{60.0, 0.0}, Far{-90.0, 0.0}, Far{0.0, 3.0}, Far{180.0, 0.0}, Far{25.0, 0.0}}) {
    SCOPED_TRACE(std::to_string(far.heading_deg) + " deg, " + std::to_string(far.lateral_m) + " m");
    // GIVEN the robot put down far from the route's start
    place(d, far.heading_deg, far.lateral_m);
    // WHEN a replay is asked for
    const CommandResult r = d.ctl({"replay", "start", "latest"});
    std::printf("placed %+.0f deg, %+.2f m: %s", far.heading_deg, far.lateral_m, r.err.c_str());
    // THEN it is refused with one line that says why
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("cannot replay '" + name + "': "), std::string::npos) << r.err;
    EXPECT_TRUE(r.err.find("not at the route's start: the view matches at best ") !=
                    std::string::npos ||
                r.err.find("of the route's start (at most 20") != std::string::npos)
        << r.err;
    // AND the robot did not move: idle, still where it was put
    std::this_thread::sleep_for(500ms);
    const json s = d.status();
    EXPECT_EQ(s["mode"], "idle") << s.dump();
    EXPECT_TRUE(s["route"].is_null()) << s.dump();
    EXPECT_NEAR(std::abs(s["sim"]["heading_error_deg"].get<double>()), std::abs(far.heading_deg),
                0.5)
        << s.dump();
    EXPECT_NEAR(std::abs(s["sim"]["lateral_error_m"].get<double>()), far.lateral_m, 0.05)
        << s.dump();
  }
  // GIVEN the robot at one of the paper's grid starts, then at the start itself
  for (const Far near : {Far{-10.0, 0.25}, Far{0.0, 0.0}}) {
    place(d, near.heading_deg, near.lateral_m);
    // WHEN a replay is asked for THEN it starts, and says how well the view matched
    const CommandResult r = d.ctl({"replay", "start", "latest", "--json"});
    std::printf("placed %+.0f deg, %+.2f m: %s", near.heading_deg, near.lateral_m, r.out.c_str());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json reply = json::parse(r.out, nullptr, false);
    ASSERT_TRUE(reply.is_object() && reply["start_check"].is_object()) << r.out;
    EXPECT_GE(reply["start_check"]["score"].get<double>(), 0.85) << r.out;
    EXPECT_EQ(reply["start_check"]["views"], 1) << r.out;  // the first view was enough
    EXPECT_NEAR(reply["start_check"]["heading_offset_deg"].get<double>(), near.heading_deg, 4.0)
        << r.out;
    EXPECT_TRUE(d.waitFor(
        [](const json& s) { return s["mode"] == "replaying" && s["progress_m"] > 0.2; }, 30s))
        << d.log();
    ASSERT_EQ(d.ctl({"replay", "stop"}).exit_code, 0);
    ASSERT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "idle"; }, 10s));
  }
  // GIVEN far off again WHEN the replay is forced THEN it starts (the override is logged)
  place(d, 60.0, 0.0);
  const CommandResult forced = d.ctl({"replay", "start", "latest", "--force", "--json"});
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(json::parse(forced.out)["start_check"]["forced"], true) << forced.out;
  // (after a first view far below min_score, the median of start_check.views views, each a
  // distinct camera frame view_interval after the one before)
  EXPECT_EQ(json::parse(forced.out)["start_check"]["views"], nav::StartCheckParams{}.views)
      << forced.out;
  EXPECT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "replaying"; }, 10s));
  ASSERT_EQ(d.ctl({"replay", "stop"}).exit_code, 0);
  EXPECT_NE(d.log().find("overridden (--force)"), std::string::npos);
  ASSERT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "idle"; }, 10s));

  // GIVEN the route file as a divsd from before the start view wrote it (the same route,
  // without the view) WHEN replayed from far off THEN it starts unchecked, with a warning
  const std::filesystem::path file = d.dir() / "routes" / (name + ".divsroute");
  const std::string bytes = readBytes(file);
  std::string error;
  auto loaded = daemon::decodeRoute(
      std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), &error);
  ASSERT_TRUE(loaded) << error;
  ASSERT_TRUE(loaded->meta.start_view.valid()) << "divsd keeps the teach's start view";
  loaded->meta.start_view = nav::StartView{};
  const std::vector<std::uint8_t> old = daemon::encodeRoute(loaded->route, loaded->meta);
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(old.data()), static_cast<std::streamsize>(old.size()));
  place(d, 60.0, 0.0);
  const CommandResult unchecked = d.ctl({"replay", "start", "latest", "--json"});
  ASSERT_EQ(unchecked.exit_code, 0) << unchecked.err;
  EXPECT_TRUE(json::parse(unchecked.out)["start_check"].is_null()) << unchecked.out;
  EXPECT_NE(d.log().find("has no start view"), std::string::npos);
  ASSERT_EQ(d.ctl({"replay", "stop"}).exit_code, 0);
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(), 0) << d.log();
}

TEST(DivsdSim, AReplayStartItsClientStoppedWaitingForIsNeverMade) {
  // GIVEN a start check that, when the first view falls short, takes 5 views 0.75 s apart (the
  // longest divsd allows: 3 s of the simulation's time, 0.75 s at --sim-speed 4), and a taught
  // route
  const ScratchDir dir("divsd-test-start-timeout");
  DivsdProcess d(dir);
  ASSERT_TRUE(startWithConfig(d, dir, "slow-check.toml", "[start_check]\nview_interval = 0.75\n"))
      << d.log();
  const std::string name = teach(d);
  ASSERT_FALSE(name.empty());
  // AND the robot far off the start, so that the check wants all its views
  place(d, 60.0, 0.0);
  // WHEN a forced replay is asked for by a client that waits 0.3 s, less than the check takes
  const auto asked = std::chrono::steady_clock::now();
  const CommandResult r = d.ctl({"replay", "start", "latest", "--force", "--timeout", "0.3"});
  const auto waited = std::chrono::steady_clock::now() - asked;
  // THEN the daemon refuses it while the client waits, saying why (not "no daemon answering")
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("within the 0.3 s the request waits"), std::string::npos) << r.err;
  EXPECT_LT(waited, 300ms);
  // AND no replay begins once the check would have ended: the robot stays where it was put
  std::this_thread::sleep_for(3s);
  const json s = d.status();
  EXPECT_EQ(s["mode"], "idle") << s.dump();
  EXPECT_NEAR(std::abs(s["sim"]["heading_error_deg"].get<double>()), 60.0, 0.5) << s.dump();
  // AND a client that waits long enough gets the same start (its check took every view)
  const CommandResult patient =
      d.ctl({"replay", "start", "latest", "--force", "--timeout", "30", "--json"});
  ASSERT_EQ(patient.exit_code, 0) << patient.err;
  EXPECT_EQ(json::parse(patient.out)["start_check"]["views"], nav::StartCheckParams{}.views)
      << patient.out;
  ASSERT_EQ(d.ctl({"replay", "stop"}).exit_code, 0);
  ASSERT_TRUE(d.waitFor([](const json& st) { return st["mode"] == "idle"; }, 10s));
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(), 0) << d.log();
}

TEST(DivsdSim, SigkillDuringATeachKeepsEarlierRoutesAndTheInterruptedOneIncomplete) {
  const ScratchDir dir("divsd-test-sigkill");
  {
    DivsdProcess d(dir);
    ASSERT_TRUE(d.start(
        {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
        << d.log();
    ASSERT_FALSE(teach(d).empty());
    place(d, 0.0, 0.0);  // back to the start: the operator drives the route from there
    ASSERT_EQ(d.ctl({"teach", "start", "second"}).exit_code, 0);
    // The mode too: a status read just after the start may still be the snapshot before it,
    // with the first teach's progress (3.99 m) — a SIGKILL then would come before any checkpoint.
    ASSERT_TRUE(d.waitFor(
        [](const json& s) {
          return s["mode"] == "teaching" && s["progress_m"].get<double>() > 2.5;
        },
        60s));
    d.kill(SIGKILL);
    d.wait();
  }
  // The first route's bytes, before the restart.
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir / "routes")) {
    files.push_back(e.path());
  }
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  const CommandResult list = d.ctl({"routes", "list", "--json"});
  ASSERT_EQ(list.exit_code, 0);
  const json routes = json::parse(list.out);
  ASSERT_EQ(routes.size(), 2U) << list.out;
  int complete = 0;
  for (const json& r : routes) {
    if (r["name"] == "second") {
      EXPECT_EQ(r["complete"], false);
      EXPECT_GE(r["length_m"].get<double>(), 1.0);  // checkpoints every metre
      EXPECT_GT(r["frames"].get<int>(), 0);
    } else {
      EXPECT_EQ(r["complete"], true);
      ++complete;
    }
  }
  EXPECT_EQ(complete, 1);
  // The incomplete route replays up to its last checkpoint (the restarted simulated robot
  // stands at the route's start).
  EXPECT_EQ(d.ctl({"replay", "start", "second"}).exit_code, 0);
  EXPECT_TRUE(
      d.waitFor([](const json& s) { return s["mode"] == "idle" && s["progress_m"] > 0.5; }, 60s));
}

/// Thread name → its allowed-CPU list (/proc's Cpus_allowed_list), for every thread of \a pid.
std::map<std::string, std::string> threadCpus(pid_t pid) {
  std::map<std::string, std::string> out;
  for (const auto& task :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    std::getline(comm, name);
    std::ifstream status(task.path() / "status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("Cpus_allowed_list:", 0) == 0) {
        out[name] = line.substr(line.find_first_not_of(" \t", sizeof "Cpus_allowed_list:" - 1));
      }
    }
  }
  return out;
}

/// At K × wall speed a host pause of one CPU looks K times longer to the daemon's staleness
/// checks, unless the world pauses with the threads that check: they share one CPU.
TEST(DivsdSim, TheWorldAndTheTimeCriticalThreadsShareOneCpu) {
  if (std::thread::hardware_concurrency() < 2) {
    GTEST_SKIP() << "one CPU";
  }
  const ScratchDir dir("divsd-test-cpus");
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  const std::map<std::string, std::string> cpus = threadCpus(d.pid());
  ASSERT_TRUE(cpus.count("divs-sim-world")) << d.log();
  const std::string world = cpus.at("divs-sim-world");
  EXPECT_EQ(world.find_first_of(",-"), std::string::npos) << "one CPU, not " << world;
  for (const char* name : {"divsd-command", "divsd-can-rx", "divsd-capture", "divsd-button"}) {
    ASSERT_TRUE(cpus.count(name)) << name;
    EXPECT_EQ(cpus.at(name), world) << name;
  }
  // AND every other thread is named by the time the control socket answers
  for (const char* name : {"divsd-estimate2", "divsd-recorder", "divsd-log", "divsd-signals"}) {
    EXPECT_TRUE(cpus.count(name)) << name;
  }
  // Estimation is not: its two pieces use two CPUs.
  ASSERT_TRUE(cpus.count("divsd-estimate"));
  EXPECT_NE(cpus.at("divsd-estimate"), world);
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(), 0) << d.log();
}

TEST(DivsdSim, RefusalsExitTwoWithOneLine) {
  const ScratchDir dir("divsd-test-refusals");
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"teach", "stop"},
                                             {"replay", "start", "latest"},
                                             {"replay", "start", "nope"},
                                             {"routes", "show", "nope"},
                                             {"routes", "delete", "nope"},
                                             {"teach", "start", "../escape"},
                                             {"pause"},
                                             {"resume"},
                                             {"recover"}}) {
    const CommandResult r = d.ctl(args);
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << r.out;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_EQ(d.status()["mode"], "idle");
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(), 0);
}

TEST(DivsdSim, SigkillDuringAReplayLeavesTheRouteIntactAndTheRestartIdle) {
  const ScratchDir dir("divsd-test-sigkill-replay");
  std::string before;
  {
    DivsdProcess d(dir);
    // Short flight-log segments, so that some are finalized before the kill.
    ASSERT_TRUE(startWithConfig(d, dir, "segments.toml", "[log]\nsegment_s = 5.0\n")) << d.log();
    const std::string name = teach(d);
    ASSERT_FALSE(name.empty());
    before = readBytes(dir / "routes" / (name + ".divsroute"));
    place(d, 0.0, 0.0);
    ASSERT_EQ(d.ctl({"replay", "start", "latest"}).exit_code, 0);
    ASSERT_TRUE(d.waitFor(  // the mode too: not the snapshot before the start (see above)
        [](const json& s) {
          return s["mode"] == "replaying" && s["progress_m"].get<double>() > 1.0;
        },
        60s));
    d.kill(SIGKILL);
    d.wait();
  }
  // The flight recorder's finalized segments all open in the independent reader; the segment
  // that was open at the kill is the only loss (no footer: a viewer would refuse it).
  std::vector<std::filesystem::path> crashed_open;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().string().ends_with(".mcap.open")) {
      crashed_open.push_back(entry.path());
    }
  }
  EXPECT_EQ(crashed_open.size(), 1U);
  const std::vector<std::filesystem::path> segments = flightLogSegments(dir);
  ASSERT_FALSE(segments.empty());
  std::string reader_output;
  const std::vector<json> verdicts = checkFlightLogs(segments, &reader_output);
  ASSERT_EQ(verdicts.size(), segments.size()) << reader_output;
  bool teach_logged = false;
  for (const json& v : verdicts) {
    EXPECT_EQ(v["ok"], true) << v.dump();
    teach_logged = teach_logged || v["topics"].contains("/camera/thumbnail");
  }
  EXPECT_TRUE(teach_logged) << "the finalized segments hold the teach";
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  EXPECT_EQ(d.status()["mode"], "idle") << "a restart never resumes by itself";
  for (const std::filesystem::path& p : crashed_open) {
    EXPECT_FALSE(std::filesystem::exists(p)) << "the crash's unreadable segment is removed";
  }
  const json routes = json::parse(d.ctl({"routes", "list", "--json"}).out);
  ASSERT_EQ(routes.size(), 1U);
  const std::string after =
      readBytes(dir / "routes" / (routes[0]["name"].get<std::string>() + ".divsroute"));
  EXPECT_EQ(after, before) << "the route file changed";
  // show and delete.
  const CommandResult show = d.ctl({"routes", "show", routes[0]["name"], "--json"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  EXPECT_EQ(json::parse(show.out)["frames"], routes[0]["frames"]);
  EXPECT_EQ(d.ctl({"routes", "delete", routes[0]["name"]}).exit_code, 0);
  EXPECT_EQ(json::parse(d.ctl({"routes", "list", "--json"}).out).size(), 0U);
}

/// The flight recorder over a teach, a replay and a fault: one channel per message type in the
/// dump, which the independent reader (@mcap/core) opens; `--since`; SIGUSR1.
TEST(DivsdSim, TheFlightRecorderLogsATeachAndAReplayAndDumpsThemToOneFile) {
  const ScratchDir dir("divsd-test-flight-log");
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  const std::string route = teach(d);
  ASSERT_FALSE(route.empty());
  const json end = replay(d, 0.0, 0.0);
  EXPECT_EQ(end["mode"], "idle") << end.dump();
  // A fault while idle (raised, then cleared: auto recovery). Seen by its record, which stays:
  // the fault mode itself lasts a fraction of a second, which a status poll may miss on a
  // loaded machine.
  ASSERT_TRUE(d.status()["last_fault"].is_null());
  ASSERT_EQ(d.ctl({"sim", "fault", "heartbeat_lost", "--for", "0.5"}).exit_code, 0);
  EXPECT_TRUE(d.waitFor([](const json& s) { return !s["last_fault"].is_null(); }, 10s));
  EXPECT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "idle"; }, 20s)) << d.log();
  const json status = d.status();
  ASSERT_TRUE(status["log"].is_object()) << status.dump();
  EXPECT_EQ(status["log"]["writing"], true) << status.dump();
  EXPECT_TRUE(status["log"]["error"].is_null()) << status.dump();
  EXPECT_EQ(status["log"]["dropped_records"], 0) << status.dump();
  EXPECT_EQ(status["log"]["lost_records"], 0) << status.dump();

  // WHEN the log is dumped
  const std::filesystem::path dump = dir / "dump.mcap";
  const CommandResult r = d.ctl({"dump-log", "--out", dump.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CommandResult recent =
      d.ctl({"dump-log", "--out", (dir / "recent.mcap").string(), "--since", "2"});
  ASSERT_EQ(recent.exit_code, 0) << recent.err;
  std::string reader_output;
  const std::vector<json> v = checkFlightLogs({dump, dir / "recent.mcap"}, &reader_output);
  ASSERT_EQ(v.size(), 2U) << reader_output;
  // THEN the independent reader opens it, with a channel per message type and its schema
  ASSERT_EQ(v[0]["ok"], true) << v[0].dump();
  const json& topics = v[0]["topics"];
  for (const char* topic :
       {"/odometry", "/divs/drift_estimate", "/control/velocity_command", "/control/wheel_setpoint",
        "/daemon/mode", "/daemon/fault", "/daemon/loop_timing", "/can/frames",
        "/divs/change_vector", "/divs/shift_vector", "/camera/thumbnail", "/divs/change_image",
        "/daemon/route"}) {
    EXPECT_TRUE(topics.contains(topic) && topics[topic].get<int>() > 0) << topic << v[0].dump();
  }
  EXPECT_EQ(v[0]["schemas"]["/camera/thumbnail"], "foxglove.CompressedImage");
  EXPECT_EQ(v[0]["schemas"]["/divs/change_image"], "foxglove.RawImage");
  EXPECT_EQ(v[0]["schemas"]["/daemon/fault"], "foxglove.Log");
  // AND change images, vectors and thumbnails of both the teach and the replay
  for (const char* topic : {"/divs/change_image", "/divs/change_vector", "/camera/thumbnail"}) {
    const json& p = v[0]["phases"][topic];
    EXPECT_GT(p.value("teach", 0), 0) << topic << v[0]["phases"].dump();
    EXPECT_GT(p.value("replay", 0), 0) << topic << v[0]["phases"].dump();
  }
  // AND the CAN frames both ways: received (encoders, heartbeats) and sent (set-points)
  EXPECT_GT(v[0]["can_directions"].value("rx", 0), 0) << v[0]["can_directions"].dump();
  EXPECT_GT(v[0]["can_directions"].value("tx", 0), 0) << v[0]["can_directions"].dump();
  // AND the route's teach start, save and replay start, by name
  std::vector<std::string> events;
  for (const json& e : v[0]["route_events"]) {
    EXPECT_EQ(e["route"], route) << e.dump();
    events.push_back(e["event"].get<std::string>());
  }
  EXPECT_EQ(events, (std::vector<std::string>{"teach_started", "teach_saved", "replay_started"}));
  EXPECT_GT(v[0]["route_events"][1]["frames"].get<int>(), 100) << v[0]["route_events"].dump();
  // idle → teaching → idle → replaying → idle → fault → idle
  EXPECT_GE(topics["/daemon/mode"].get<int>(), 6) << v[0].dump();
  EXPECT_GE(topics["/daemon/fault"].get<int>(), 2) << v[0].dump();  // raised and cleared
  const json& metadata = v[0]["metadata"];
  for (const char* name : {"divsd", "config", "scenario", "route"}) {
    EXPECT_NE(std::find(metadata.begin(), metadata.end(), name), metadata.end()) << name;
  }
  // AND the configuration logged is the one the daemon ran with: under --sim the scenario's
  // method (continuous steering; the configuration file's default is the paper's law)
  const std::string config = v[0]["metadata_values"]["config"].value("divsd.toml", "");
  EXPECT_NE(config.find("mode = \"continuous\""), std::string::npos) << config;
  EXPECT_NE(v[0]["metadata_values"]["scenario"].value("scenario.toml", "").find("short_corridor"),
            std::string::npos);
  EXPECT_EQ(v[0]["metadata_values"]["route"].value("route", ""), route);
  // AND --since keeps only the last seconds (of the daemon's clock: simulated time here)
  ASSERT_EQ(v[1]["ok"], true) << v[1].dump();
  EXPECT_LT(v[1]["messages"].get<int>(), v[0]["messages"].get<int>() / 4);
  EXPECT_LE(v[1]["last_ns"].get<double>() - v[1]["first_ns"].get<double>(), 2.5e9) << v[1].dump();
  // AND a dump that cannot be written is refused with one line, changing nothing
  const CommandResult bad = d.ctl({"dump-log", "--out", (dir / "no" / "such" / "x.mcap").string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  // AND SIGUSR1 dumps into LOGS_DIR/dumps
  d.kill(SIGUSR1);
  std::vector<std::filesystem::path> dumps;
  for (int i = 0; i < 100 && dumps.empty(); ++i) {
    std::this_thread::sleep_for(100ms);
    if (std::filesystem::is_directory(dir / "dumps")) {
      for (const auto& entry : std::filesystem::directory_iterator(dir / "dumps")) {
        if (entry.path().extension() == ".mcap") {
          dumps.push_back(entry.path());
        }
      }
    }
  }
  ASSERT_EQ(dumps.size(), 1U) << d.log();
  const std::vector<json> signalled = checkFlightLogs(dumps, &reader_output);
  ASSERT_EQ(signalled.size(), 1U) << reader_output;
  EXPECT_EQ(signalled[0]["ok"], true) << signalled[0].dump();
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(), 0) << d.log();
  // AND after a clean stop every segment is finalized: none is left open
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    EXPECT_FALSE(entry.path().string().ends_with(".mcap.open")) << entry.path();
  }
}

/// A full log disk (a 1 MB tmpfs) during a teach and a replay: the robot drives the route to
/// its end, the recorder says what is wrong, and the route (on another file system) is whole.
TEST(DivsdSim, AFullLogDiskNeverStopsTheRobotNorTouchesTheRoute) {
  if (geteuid() != 0) {
    GTEST_SKIP() << "mounting the small tmpfs needs root (CI runs as root)";
  }
  const ScratchDir dir("divsd-test-full-log-disk");
  const std::filesystem::path logs = dir / "logs";
  std::filesystem::create_directories(logs);
  ASSERT_EQ(std::system(("mount -t tmpfs -o size=1m divsd-test-logs " + logs.string()).c_str()), 0);
  struct Unmount {
    std::string path;
    ~Unmount() { (void)std::system(("umount -l " + path).c_str()); }
  } unmount{logs.string()};
  std::string route_bytes;
  {
    DivsdProcess d(dir);
    d.setLogsDir(logs);
    ASSERT_TRUE(d.start(
        {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
        << d.log();
    const std::string name = teach(d);
    ASSERT_FALSE(name.empty());
    route_bytes = readBytes(dir / "routes" / (name + ".divsroute"));
    const json end = replay(d, 0.0, 0.0);
    // THEN the replay drove to the route's end, no fault
    EXPECT_EQ(end["mode"], "idle") << end.dump();
    EXPECT_DOUBLE_EQ(end["progress_m"].get<double>(), end["route_length_m"].get<double>());
    EXPECT_TRUE(end["faults"].empty()) << end.dump();
    // AND the recorder reports the full disk and what it lost
    EXPECT_FALSE(end["log"]["error"].is_null()) << end.dump();
    EXPECT_GT(end["log"]["lost_records"].get<double>(), 0.0) << end.dump();
    EXPECT_NE(d.log().find("flight recorder:"), std::string::npos) << d.log();
    d.kill(SIGTERM);
    EXPECT_EQ(d.wait(), 0) << d.log();
    // AND the route file is as saved
    EXPECT_EQ(readBytes(dir / "routes" / (name + ".divsroute")), route_bytes);
  }
  // AND what the recorder finalized before the disk filled is readable
  const std::vector<std::filesystem::path> segments = flightLogSegments(logs);
  if (!segments.empty()) {
    std::string reader_output;
    for (const json& v : checkFlightLogs(segments, &reader_output)) {
      EXPECT_EQ(v["ok"], true) << v.dump();
    }
  }
}

TEST(DivsdSim, AutostartReplaysTheLatestRouteAtBoot) {
  const ScratchDir dir("divsd-test-autostart");
  {
    DivsdProcess d(dir);
    ASSERT_TRUE(d.start(
        {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
        << d.log();
    ASSERT_FALSE(teach(d).empty());
    d.kill(SIGTERM);
    ASSERT_EQ(d.wait(), 0);
  }
  // The simulated robot starts at the route's start again (a fresh world): autostart drives it.
  DivsdProcess d(dir);
  ASSERT_TRUE(startWithConfig(d, dir, "autostart.toml",
                              "[autostart]\nenabled = true\nroute = \"latest\"\ndelay_s = 1.0\n"))
      << d.log();
  EXPECT_TRUE(d.waitFor([](const json& s) { return s["mode"] == "replaying"; }, 30s)) << d.log();
  const auto end = d.waitFor(
      [](const json& s) { return s["mode"] == "idle" && s["progress_m"].get<double>() > 3.0; },
      120s);
  ASSERT_TRUE(end) << d.log();
  EXPECT_DOUBLE_EQ((*end)["progress_m"].get<double>(), (*end)["route_length_m"].get<double>());
}

TEST(DivsdSim, TenThousandFuzzedControlRequestsLeaveItAnswering) {
  const ScratchDir dir("divsd-test-fuzz");
  DivsdProcess d(dir);
  ASSERT_TRUE(d.start(
      {"--sim", scenario("tests/daemon/scenarios/short_corridor.toml"), "--sim-speed", kSpeed}))
      << d.log();
  // dump-log requests write into the test's directory; a mutated one may still name a file
  // beside it, and those are removed at the end (this test runs alone: RUN_SERIAL)
  daemon::testing::RequestFuzzer fuzzer(20261217, (dir / "fuzz.mcap").string());
  const std::set<std::filesystem::path> files_before = temporaryFiles();
  daemon::testing::ControlTestClient client;
  ASSERT_TRUE(client.connect(d.socket()));
  int replies = 0;
  for (int i = 0; i < 10000; ++i) {
    const std::string line = fuzzer.next();
    ASSERT_TRUE(client.send(line + "\n")) << "request " << i;
    const auto reply = client.readLine();
    ASSERT_TRUE(reply) << "no reply to request " << i << ": " << line << "\n" << d.log();
    const auto parsed = daemon::parseReply(*reply);
    ASSERT_TRUE(std::holds_alternative<daemon::ParsedReply>(parsed)) << *reply;
    ++replies;
    const auto* error =
        std::get_if<daemon::ControlError>(&std::get<daemon::ParsedReply>(parsed).reply);
    if (error != nullptr && error->code == daemon::ErrorCode::kTooLarge) {
      ASSERT_TRUE(client.connect(d.socket()));
    }
  }
  EXPECT_EQ(replies, 10000);
  ASSERT_TRUE(d.alive()) << d.log();
  const json s = d.status();
  ASSERT_TRUE(s.contains("mode")) << d.log();
  // Whatever the fuzz left it in, it still stops and exits cleanly.
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait(30s), 0) << d.log();
  for (const std::filesystem::path& file : temporaryFiles()) {
    if (files_before.count(file) == 0) {
      std::error_code ec;
      std::filesystem::remove(file, ec);
    }
  }
}

TEST(Divsd, CheckConfigAcceptsTheShippedFileAndRefusesABadOneWithFileAndLine) {
  const ScratchDir dir("divsd-test-config");
  std::filesystem::create_directories(dir);
  const CommandResult good =
      runCommand({DivsdProcess::divsd(), "--check-config", scenario("config/divsd.toml")}, dir);
  EXPECT_EQ(good.exit_code, 0) << good.err;
  const std::filesystem::path bad = dir / "bad.toml";
  std::ofstream(bad) << "[loop]\nrate_hz = 50\nrate_hzz = 3\n";
  const CommandResult r = runCommand({DivsdProcess::divsd(), "--check-config", bad.string()}, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind(bad.string() + ":3:", 0), 0U) << r.err;
  // --print-config gives a file --check-config accepts.
  const CommandResult printed = runCommand(
      {DivsdProcess::divsd(), "--print-config", "--config", scenario("config/divsd.toml")}, dir);
  ASSERT_EQ(printed.exit_code, 0);
  std::ofstream(dir / "printed.toml") << printed.out;
  EXPECT_EQ(
      runCommand({DivsdProcess::divsd(), "--check-config", (dir / "printed.toml").string()}, dir)
          .exit_code,
      0);
}

TEST(Divsctl, NoDaemonAnsweringExitsThree) {
  const ScratchDir dir("divsd-test-nodaemon");
  std::filesystem::create_directories(dir);
  const CommandResult r = runCommand(
      {DivsdProcess::divsctl(), "--socket", (dir / "none.sock").string(), "status"}, dir);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("none.sock"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace divsnav::test
