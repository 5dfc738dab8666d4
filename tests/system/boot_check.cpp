// The systemd boot test's program (tests/system/boot_test.sh, label "system"). It runs in the
// qemu guest, as root:
//
//   boot_check vivid                      sets vivid's loopback up (before systemd boots) and
//                                         prints its capture node: divsd's [camera] device
//   boot_check route CONFIG ROUTES NAME   teaches NAME offline into the route store ROUTES: the
//                                         synthetic corridor seen along 1.5 m straight, with
//                                         CONFIG's parameters (the route autostart replays)
//   boot_check run                        the checks, as a unit of the booted system, while
//                                         divsd.service (installed by `cmake --install`, as
//                                         the README says) runs on vcan0 (divs-fwsim.service
//                                         as the motor controller), vivid and gpio-sim
//
// The checks, in order (each prints PASS or FAIL; the exit status is the number of failures):
//  1. divsd.service is active (running) through READY=1, as user divsd without capabilities,
//     its real-time threads SCHED_FIFO, its memory locked, its control socket from divsd.socket;
//  2. the autostart replays the route "latest" at boot and drives the firmware model;
//  3. a press of gpio-sim's teach button starts a teach (and the next one saves it);
//  4. SIGKILL: systemd restarts divsd (Restart=on-failure) and the routes are intact;
//  5. the watchdog: a divsd whose command loop is frozen (the test-only
//     --test-freeze-command-loop-after, through a runtime drop-in) is killed and restarted;
//  6. the control socket refuses a user outside group divsd, and serves one in it;
//  7. `systemctl stop divsd` mid-replay: the last set-point on the bus is zero, the wheels stop;
//  8. a divsctl connection of a group member starts the stopped divsd (socket activation).

#include <grp.h>
#include <linux/videodev2.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "divsnav/config/diagnostics.h"
#include "divsnav/daemon/daemon_config.h"
#include "divsnav/daemon/route_file.h"
#include "divsnav/daemon/route_store.h"
#include "divsnav/nav/teach_recorder.h"
#include "guest_devices.h"

namespace divsnav::test {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr double kTeachWheelRadS = 2.0;  // 0.2 m/s, as the guest test teaches
constexpr const char* kDivsctl = "/usr/bin/divsctl";
constexpr const char* kDropIn = "/run/systemd/system/divsd.service.d/50-boot-test-freeze.conf";

int g_failures = 0;
const Clock::time_point g_t0 = Clock::now();

double elapsed() {
  return std::chrono::duration<double>(Clock::now() - g_t0).count();
}

void step(const std::string& what) {
  std::printf("[%6.1f s] %s\n", elapsed(), what.c_str());
  std::fflush(stdout);
}

bool check(bool ok, const std::string& what, const std::string& detail = "") {
  std::printf("[%6.1f s] %s %s%s%s\n", elapsed(), ok ? "PASS" : "FAIL", what.c_str(),
              detail.empty() ? "" : ": ", detail.c_str());
  std::fflush(stdout);
  if (!ok) {
    ++g_failures;
  }
  return ok;
}

struct Run {
  int status = -1;
  std::string out;  ///< stdout and stderr
};

/// `sh -c COMMAND 2>&1`.
Run sh(const std::string& command) {
  Run r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) {
    return r;
  }
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), p)) > 0) {
    r.out.append(buffer.data(), n);
  }
  const int status = ::pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) {
    s.pop_back();
  }
  return s;
}

/// `systemctl show UNIT -p NAME --value`.
std::string prop(const std::string& name, const std::string& unit = "divsd.service") {
  return trim(sh("systemctl show " + unit + " -p " + name + " --value").out);
}

/// divsd.service's state in one `systemctl show` (under TCG every process start counts).
struct ServiceState {
  bool running = false;  ///< active (running)
  long main_pid = 0;
  long restarts = -1;
};

ServiceState serviceState() {
  ServiceState st;
  std::istringstream in(
      sh("systemctl show divsd.service -p ActiveState,SubState,MainPID,NRestarts").out);
  bool active = false;
  bool running = false;
  for (std::string line; std::getline(in, line);) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) {
      continue;
    }
    const std::string key = line.substr(0, eq);
    const std::string value = line.substr(eq + 1);
    if (key == "ActiveState") {
      active = value == "active";
    } else if (key == "SubState") {
      running = value == "running";
    } else if (key == "MainPID" && !value.empty()) {
      st.main_pid = std::stol(value);
    } else if (key == "NRestarts" && !value.empty()) {
      st.restarts = std::stol(value);
    }
  }
  st.running = active && running;
  return st;
}

long propLong(const std::string& name) {
  const std::string v = prop(name);
  return v.empty() ? -1 : std::stol(v);
}

bool runningActive() {
  return serviceState().running;
}

/// Waits until divsd.service runs again with another main process than \a old_pid.
bool waitRestarted(long old_pid, std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    const ServiceState st = serviceState();
    if (st.running && st.main_pid > 0 && st.main_pid != old_pid) {
      return true;
    }
    std::this_thread::sleep_for(500ms);
  }
  return false;
}

/// divsctl status --json as root (an empty object when it fails).
json status() {
  const Run r = sh(std::string(kDivsctl) + " status --json");
  if (r.status != 0) {
    return json::object();
  }
  const json j = json::parse(r.out, nullptr, false);
  return j.is_discarded() ? json::object() : j;
}

std::optional<json> waitStatus(const std::function<bool(const json&)>& done,
                               std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    const json s = status();
    if (!s.empty() && done(s)) {
      return s;
    }
    std::this_thread::sleep_for(500ms);
  }
  return std::nullopt;
}

bool waitUntil(const std::function<bool()>& done, std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (done()) {
      return true;
    }
    std::this_thread::sleep_for(500ms);
  }
  return done();
}

std::string journal(const std::string& args) {
  return sh("journalctl --no-pager -o cat " + args).out;
}

bool contains(const std::string& s, const std::string& needle) {
  return s.find(needle) != std::string::npos;
}

/// /proc/PID/status's line KEY ("" when missing), without the key.
std::string procStatus(long pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) {
      std::string v = line.substr(key.size() + 1);
      v.erase(0, v.find_first_not_of(" \t"));
      return v;
    }
  }
  return "";
}

/// Threads of \a pid scheduled SCHED_FIFO (policy 1: field 41 of /proc/PID/task/TID/stat).
int fifoThreads(long pid) {
  int n = 0;
  std::error_code ec;
  for (const auto& t :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream in(t.path() / "stat");
    std::string stat;
    std::getline(in, stat);
    const std::size_t close = stat.rfind(')');
    if (close == std::string::npos) {
      continue;
    }
    std::istringstream fields(stat.substr(close + 2));
    std::string f;
    // Fields after the name start at 3 (state); policy is field 41.
    for (int i = 3; i <= 41 && fields >> f; ++i) {
      if (i == 41 && f == "1") {
        ++n;
      }
    }
  }
  return n;
}

int cmdVivid() {
  VividLoopback loop;
  bool ok = false;
  for (int i = 0; i < 50 && !(ok = loop.open(V4L2_PIX_FMT_GREY)); ++i) {
    std::this_thread::sleep_for(100ms);
  }
  if (!ok) {
    std::cerr << "vivid loopback: " << loop.error() << "\n";
    return 1;
  }
  std::cout << loop.capturePath() << "\n";
  return 0;
}

int cmdRoute(const std::string& config_path, const std::string& routes_dir,
             const std::string& name) {
  config::Diagnostics diagnostics(config_path);
  const std::optional<daemon::DaemonConfig> c = daemon::loadDaemonConfig(diagnostics);
  if (!c) {
    std::cerr << (diagnostics.error() ? diagnostics.error()->message : "invalid config") << "\n";
    return 1;
  }
  const int w = c->camera.width_px;
  const int h = c->camera.height_px;
  nav::TeachRecorder recorder;
  if (auto e = recorder.configure(c->divs, c->nav, w, h, daemon::routeCapacityFrames(*c))) {
    std::cerr << *e << "\n";
    return 1;
  }
  const eval::CorridorScene scene(7);  // the scene guest_devices.h's FrameFeeder shows
  msg::Odometry odometry;
  recorder.start(odometry);
  const double speed_mps = kTeachWheelRadS * kWheelRadiusM;
  std::vector<std::uint8_t> image(static_cast<std::size_t>(w * h));
  // 25 frames a second at the teach speed, as the feeder and vivid deliver them.
  for (int k = 0; k * 0.04 * speed_mps <= 1.5; ++k) {
    const double x_m = k * 0.04 * speed_mps;
    const cv::Mat small = scene.render(x_m, 0.0, 0.0, kRenderW, kRenderH);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        image[static_cast<std::size_t>(y * w + x)] = small.at<std::uint8_t>(y / kScale, x / kScale);
      }
    }
    odometry.timestamp_ns = static_cast<std::int64_t>(k) * 40'000'000;
    odometry.distance_m = x_m;
    odometry.pose.x_m = x_m;
    core::ImageView view;
    view.data = image.data();
    view.width = w;
    view.height = h;
    view.stride_bytes = w;
    (void)recorder.offer(view, odometry, msg::Twist{speed_mps, 0.0});
  }
  const nav::Route route = recorder.takeRoute();
  daemon::RouteStore store(routes_dir);
  if (auto e = store.open()) {
    std::cerr << *e << "\n";
    return 1;
  }
  daemon::RouteMeta meta = daemon::makeRouteMeta(route.params(), 1'797'544'200'000'000'000);
  meta.camera_hfov_deg = c->nav.ground.camera_hfov_deg;
  meta.complete = true;
  if (auto e = store.save(name, route, meta)) {
    std::cerr << *e << "\n";
    return 1;
  }
  std::cout << name << ": " << route.length_m() << " m, " << route.profileSize() << " frames\n";
  return 0;
}

/// Non-zero set-points since \a t_ns.
int moving(const CanSide& can, std::int64_t t_ns) {
  int n = 0;
  for (const ObservedSetpoint& s : can.setpointsSince(t_ns)) {
    n += s.zero() ? 0 : 1;
  }
  return n;
}

/// Back to idle for the next step: a replay stopped, a fault recovered.
void settleIdle() {
  for (int i = 0; i < 20; ++i) {
    const json s = status();
    if (s.value("mode", "") == "idle") {
      return;
    }
    (void)sh(std::string(kDivsctl) + " replay stop");
    (void)sh(std::string(kDivsctl) + " recover");
    std::this_thread::sleep_for(500ms);
  }
}

int cmdRun() {
  step("setup: gpio-sim button, vivid output, vcan0 (divs-fwsim.service), frames");
  std::string error;
  Button button;
  VividOutput out;
  CanSide can;
  if (!check(button.open(error), "gpio-sim teach button", error) ||
      !check(out.open(V4L2_PIX_FMT_GREY), "vivid output node", out.error()) ||
      !check(can.start("vcan0", error), "vcan0", error)) {
    return g_failures;
  }
  if (!check(waitUntil([&] { return can.pose().valid; }, 30s),
             "divs-fwsim.service reports encoders on vcan0",
             prop("ActiveState", "divs-fwsim.service"))) {
    return g_failures;
  }
  FrameFeeder feeder(out, can);
  feeder.start();

  step("1. divsd.service active (running) through READY=1");
  const bool active = waitUntil(runningActive, 120s);
  std::ifstream uptime_file("/proc/uptime");
  double uptime_s = 0;
  uptime_file >> uptime_s;
  check(active, "divsd.service active (running)",
        prop("ActiveState") + "/" + prop("SubState") + ", " + std::to_string(uptime_s) +
            " s after the kernel started; " + prop("StatusText"));
  if (!active) {
    std::printf("%s\n", journal("-b -u divsd").c_str());
    return g_failures;
  }
  check(prop("Type") == "notify" && !prop("StatusText").empty(),
        "Type=notify, STATUS= sent with READY=1", prop("StatusText"));
  const std::string first_log = journal("-b -u divsd");
  check(contains(first_log, "ready: "), "divsd logged its readiness");
  check(contains(first_log, "(from systemd)"), "control socket passed by divsd.socket");
  const long pid = propLong("MainPID");
  const passwd* divsd_user = ::getpwnam("divsd");
  check(divsd_user != nullptr &&
            procStatus(pid, "Uid").rfind(std::to_string(divsd_user->pw_uid) + "\t", 0) == 0,
        "runs as user divsd (sysusers.d)", procStatus(pid, "Uid"));
  check(procStatus(pid, "CapEff") == "0000000000000000" &&
            procStatus(pid, "CapBnd") == "0000000000000000",
        "no capability (effective and bounding set)", procStatus(pid, "CapBnd"));
  check(procStatus(pid, "NoNewPrivs") == "1" && procStatus(pid, "Seccomp") == "2",
        "NoNewPrivileges and a seccomp filter", procStatus(pid, "Seccomp"));
  const std::string locked = procStatus(pid, "VmLck");
  check(!locked.empty() && locked.rfind("0 kB", 0) != 0, "mlockall under LimitMEMLOCK", locked);
  check(fifoThreads(pid) >= 4, "SCHED_FIFO threads under LimitRTPRIO",
        std::to_string(fifoThreads(pid)) + " threads");
  check(!contains(first_log, "refused") && !contains(first_log, "mlockall failed"),
        "no real-time warning in the journal");
  const group* gpio = ::getgrnam("gpio");
  const std::string chip =
      std::getenv("DIVSNAV_GPIOSIM_CHIP") ? std::getenv("DIVSNAV_GPIOSIM_CHIP") : "";
  struct stat chip_stat {};
  check(gpio != nullptr && ::stat(chip.c_str(), &chip_stat) == 0 &&
            chip_stat.st_gid == gpio->gr_gid && (chip_stat.st_mode & 0060) == 0060,
        "udev rule: " + chip + " in group gpio, rw");

  step("2. autostart at boot replays route 'latest' (the seeded route) and drives the firmware");
  const std::int64_t boot_ns = 0;  // every set-point since the test started
  // (Under TCG the replay may be over by the first look: its route and progress stay.)
  const auto replaying = waitStatus(
      [](const json& s) {
        return s["route"] == "seed" && (s["mode"] == "replaying" || s["progress_m"] > 0.3);
      },
      90s);
  check(replaying.has_value() && contains(journal("-b -u divsd"), "autostart: replaying route"),
        "autostart replays 'seed'", status().dump());
  const bool drove = waitUntil([&] { return can.pose().x_m > 0.3; }, 60s);
  check(drove && moving(can, boot_ns) > 10, "the firmware model drove the robot",
        "x " + std::to_string(can.pose().x_m) + " m, " + std::to_string(moving(can, boot_ns)) +
            " non-zero set-points");
  const auto ended = waitStatus([](const json& s) { return s["mode"] != "replaying"; }, 60s);
  step("replay ended: " + (ended ? ended->dump() : status().dump()));
  settleIdle();

  step("3. the teach button starts a teach");
  std::this_thread::sleep_for(1s);
  can.resetPose();
  check(button.shortPress(), "button press");
  const bool teaching =
      waitStatus([](const json& s) { return s["mode"] == "teaching"; }, 20s).has_value();
  check(teaching, "a button press on gpio-sim starts a teach", status().dump());
  std::string taught;
  if (teaching) {
    can.setOperator(true, kTeachWheelRadS, kTeachWheelRadS);
    (void)waitUntil([&] { return can.pose().x_m >= 1.0; }, 60s);
    can.setOperator(false, 0, 0);
    std::this_thread::sleep_for(1500ms);
    check(button.shortPress(), "button press");
    const auto idle = waitStatus([](const json& s) { return s["mode"] == "idle"; }, 20s);
    const Run list = sh(std::string(kDivsctl) + " routes list --json");
    const json routes = json::parse(list.out, nullptr, false);
    bool saved = false;
    if (routes.is_array()) {
      for (const json& r : routes) {
        if (r["name"] != "seed" && r["complete"] == true && r["length_m"] > 0.8) {
          saved = true;
          taught = r["name"];
        }
      }
    }
    check(idle && saved, "the next press saves the route", list.out);
  }

  step("4./5. SIGKILL, then a frozen command loop: systemd restarts divsd; the routes stay");
  // The restart after the SIGKILL runs the test-only freeze (a runtime drop-in, removed once it
  // runs): its command loop stops 15 s after the start, the watchdog must kill it, and the
  // next restart is a normal divsd again.
  const std::string routes_before = sh(std::string(kDivsctl) + " routes list --json").out;
  const ServiceState before = serviceState();
  std::filesystem::create_directories(std::filesystem::path(kDropIn).parent_path());
  std::ofstream(kDropIn) << "[Service]\nExecStart=\n"
                            "ExecStart=/usr/sbin/divsd --test-freeze-command-loop-after 15\n";
  (void)sh("systemctl daemon-reload");
  (void)sh("kill -KILL " + std::to_string(before.main_pid));
  const bool restarted = waitRestarted(before.main_pid, 90s);
  const ServiceState frozen = serviceState();
  check(restarted && frozen.restarts == before.restarts + 1,
        "Restart=on-failure: systemd restarted divsd after SIGKILL",
        "NRestarts " + std::to_string(frozen.restarts) + ", MainPID " +
            std::to_string(frozen.main_pid));
  std::filesystem::remove(kDropIn);
  (void)sh("systemctl daemon-reload");
  const bool watchdog_restart = waitRestarted(frozen.main_pid, 120s);
  const ServiceState after_watchdog = serviceState();
  const std::string wlog = journal("-b -u divsd");
  check(watchdog_restart && contains(wlog, "Watchdog timeout") &&
            after_watchdog.restarts == frozen.restarts + 1,
        "the watchdog killed the divsd whose command loop froze, systemd restarted it",
        "NRestarts " + std::to_string(after_watchdog.restarts));
  check(contains(wlog, "TEST ONLY: the command loop freezes") &&
            contains(wlog, "watchdog: no progress of the command loop"),
        "divsd named the stuck loop in the journal");
  const std::string routes_after = sh(std::string(kDivsctl) + " routes list --json").out;
  check(!routes_before.empty() &&
            json::parse(routes_before, nullptr, false) == json::parse(routes_after, nullptr, false),
        "routes intact after both kills", routes_after);

  step("6. the control socket and group divsd");
  struct stat sock {};
  const group* divsd_group = ::getgrnam("divsd");
  check(::stat("/run/divsd/divsd.sock", &sock) == 0 && divsd_group != nullptr &&
            sock.st_gid == divsd_group->gr_gid && (sock.st_mode & 0777) == 0660,
        "/run/divsd/divsd.sock is 0660, group divsd");
  const Run outsider = sh("setpriv --reuid=nobody --regid=nogroup --clear-groups " +
                          std::string(kDivsctl) + " status");
  check(outsider.status == 3 && contains(outsider.out, "ermission denied"),
        "refused to a user outside group divsd", outsider.out);
  const Run member = sh("setpriv --reuid=nobody --regid=nogroup --groups=divsd " +
                        std::string(kDivsctl) + " status");
  check(member.status == 0, "served to a member of group divsd", member.out);

  step("7. systemctl stop mid-replay: the wheels at zero");
  settleIdle();
  std::this_thread::sleep_for(1s);
  can.resetPose();
  const Run start = sh(std::string(kDivsctl) + " replay start latest");
  const std::int64_t replay_from = nowNs();
  // The divsd the watchdog restarted autostarts its own replay delay_s after its start: that
  // replay may have begun since settleIdle(), and then it is the one to stop.
  const bool mid_replay = start.status == 0 || status().value("mode", "") == "replaying";
  const bool driving = waitUntil([&] { return moving(can, replay_from) > 10; }, 60s);
  check(mid_replay && driving, "replaying, wheels commanded", start.out);
  const std::int64_t stop_ns = nowNs();
  const auto stop_t0 = Clock::now();
  const Run stop = sh("systemctl stop divsd.service");
  const double stop_s = std::chrono::duration<double>(Clock::now() - stop_t0).count();
  std::this_thread::sleep_for(1s);
  const std::vector<ObservedSetpoint> after = can.setpointsSince(stop_ns);
  check(stop.status == 0 && prop("ActiveState") == "inactive" && prop("Result") == "success",
        "stopped cleanly",
        stop.out + " in " + std::to_string(stop_s) + " s, Result " + prop("Result") + ", status " +
            prop("ExecMainStatus"));
  check(!after.empty() && after.back().zero(), "the last set-point divsd sent is zero",
        std::to_string(after.size()) + " set-points after the stop request");
  const CanSide::Pose p1 = can.pose();
  std::this_thread::sleep_for(1s);
  const CanSide::Pose p2 = can.pose();
  check(std::abs(p2.x_m - p1.x_m) < 0.002, "the wheels stand",
        std::to_string(p1.x_m) + " -> " + std::to_string(p2.x_m));
  const std::string slog = journal("-b -u divsd");
  check(contains(slog, "signal SIGTERM: stopping") && contains(slog, "divsd stopped"),
        "SIGTERM, then the robot stopped before the exit");

  step("8. socket activation: a divsctl of group divsd starts the stopped divsd");
  const Run activated = sh("setpriv --reuid=nobody --regid=nogroup --groups=divsd " +
                           std::string(kDivsctl) + " --timeout 90 status");
  check(activated.status == 0 && waitUntil(runningActive, 30s),
        "divsd.socket activated divsd.service", activated.out);
  feeder.stop();
  can.stop();
  // Where the time went (TCG): each start of divsd, its readiness, each end.
  std::printf("---- divsd.service starts and ends ----\n%s\n",
              sh("journalctl --no-pager -b -o short-monotonic -u divsd | grep -E "
                 "'Start|Scheduled|ready:|Watchdog|Main process|Deactivated|stopped'")
                  .out.c_str());
  if (g_failures > 0) {
    std::printf("---- journal of divsd and divs-fwsim (tail) ----\n%s\n",
                sh("journalctl --no-pager -b -u divsd -u divs-fwsim | tail -150").out.c_str());
  }
  std::printf("boot check: %d failure(s), %.1f s\n", g_failures, elapsed());
  return g_failures;
}

}  // namespace
}  // namespace divsnav::test

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IONBF, 0);
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 1 && args[0] == "vivid") {
    return divsnav::test::cmdVivid();
  }
  if (args.size() == 4 && args[0] == "route") {
    return divsnav::test::cmdRoute(args[1], args[2], args[3]);
  }
  if (args.size() == 1 && args[0] == "run") {
    return std::min(divsnav::test::cmdRun(), 100);
  }
  std::cerr << "usage: boot_check vivid | route CONFIG ROUTES_DIR NAME | run\n";
  return 2;
}
