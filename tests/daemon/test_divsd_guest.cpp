// Kernel test (run in the qemu guest, label "kernel"): divsd on the real drivers. Its camera reads
// vivid's capture node, its CAN link talks to the firmware model (divs-fwsim) on vcan0, its teach
// button is gpio-sim's line "teach_button". The test closes the loop: it reads the firmware's
// encoder reports from vcan0 like any other node, integrates the robot's pose from them and
// writes the synthetic corridor seen from that pose into vivid's output node (→ the capture
// node). It is the operator, too: while teaching it sends the wheel set-points.
// divsd's [camera] device is a symlink to vivid's capture node that the test makes once vivid is
// set up and removes when the camera goes, the way udev keeps /dev/v4l/by-id/...: a freshly
// loaded vivid must get the loopback's timings before divsd streams from it (vivid refuses
// them while it does), and vivid registers its disconnected nodes again as soon as their last
// user has closed them (which would let divsd open them before the rmmod).
// Steps:
// 1. teach a short straight route with the button;
// 2. replay it to the end;
// 3. the camera unplug mid-replay: vivid's Disconnect (the nodes leave /dev, every call on
//    divsd's open one answers ENODEV: camera_stale, zero set-points); divsd closes the dead
//    node by itself and the test its own (checked in /proc/<pid>/fd and maps); `rmmod vivid`
//    must succeed (the module cannot go while a file of it is open); with /dev/video0 gone,
//    divsd stays in fault sending zero set-points, and keeps running, for 2 s; `modprobe vivid
//    $DIVSNAV_VIVID_OPTS`, the loopback set up as at the start, the link made, the frames fed
//    again: divsd reopens the camera by itself (it retries once a second) and the replay waits
//    paused;
// 4. the CAN silence (divs-fwsim killed) mid-replay, and the firmware back.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/v4l2-dv-timings.h>
#include <linux/videodev2.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "divsd_process.h"
#include "guest_devices.h"

namespace divsnav::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr double kTeachWheelRadS = 2.0;  // 0.2 m/s
constexpr double kTeachLengthM = 1.5;
// The replay starts where the teach did. (A heading offset at the replay's start, which only
// the camera sees, was turned back in most runs, but 2 of about 15 such replays never got a
// usable estimate over low_confidence_distance and went to fault: not reliable enough yet.)
// Generous for TCG, same meaning as the defaults (see config/divsd.toml).
constexpr int kCameraStaleMs = 1500;
constexpr int kOdometryStaleMs = 1000;
constexpr int kHeartbeatTimeoutMs = 1000;

// The guest pipes the job's output: unbuffered, so a VM killed at its timeout still shows how
// far the test got.
[[maybe_unused]] const int kUnbuffered = [] {
  std::setvbuf(stdout, nullptr, _IONBF, 0);
  return 0;
}();

/// divs-fwsim on vcan0 as a child process.
class Firmware {
 public:
  explicit Firmware(std::filesystem::path log) : log_(std::move(log)) {}
  ~Firmware() { kill(SIGKILL); }
  bool start() {
    const std::vector<std::string> argv = {DIVS_FWSIM_PATH, "--interface",         "vcan0",
                                           "--node",        std::to_string(kNode), "--verbose"};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    std::vector<char*> args;
    for (const std::string& a : argv)
      args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int r = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    return r == 0;
  }
  void kill(int signal) {
    if (pid_ > 0) {
      ::kill(pid_, signal);
      if (signal == SIGKILL) {
        int status = 0;
        waitpid(pid_, &status, 0);
        pid_ = -1;
      }
    }
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::filesystem::path log_;
  pid_t pid_ = -1;
};

std::string configText(const std::string& camera) {
  return "[divs]\n"
         "downscale = " +
         std::to_string(kScale) +
         "\n"
         "[control]\n"
         "mode = \"continuous\"\n"
         "[camera]\n"
         "device = \"" +
         camera +
         "\"\n"
         "width = 640\n"
         "height = 480\n"
         "fps = 30\n"
         "pixel_format = \"GREY\"\n"
         "[can]\n"
         "interface = \"vcan0\"\n"
         "node_id = 1\n"
         "heartbeat_timeout_ms = " +
         std::to_string(kHeartbeatTimeoutMs) +
         "\n"
         "encoder_timeout_ms = 500\n"
         "command_timeout_ms = 500\n"
         "[button]\n"
         "enabled = true\n"
         "line = \"teach_button\"\n"
         "active_low = true\n"
         "debounce_ms = 20\n"
         "long_press_ms = 3000\n"
         "[loop]\n"
         "realtime = false\n"
         "[safety]\n"
         "camera_stale_ms = " +
         std::to_string(kCameraStaleMs) +
         "\n"
         "odometry_stale_ms = " +
         std::to_string(kOdometryStaleMs) +
         "\n"
         "low_confidence_time_s = 10.0\n"
         "recovery = \"auto\"\n"
         "[routes]\n"
         "max_route_length_m = 20.0\n";
}

/// The pid of the process whose executable is \a exe (the guest runs one divsd), -1 if none.
pid_t pidOf(const std::filesystem::path& exe) {
  std::error_code ec;
  const std::filesystem::path want = std::filesystem::weakly_canonical(exe, ec);
  std::filesystem::directory_iterator it("/proc", ec);
  for (; !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos)
      continue;
    std::error_code e;
    if (std::filesystem::read_symlink(it->path() / "exe", e) == want && !e)
      return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

/// What process \a pid holds of a V4L2 node: its fds on /dev/video… (an unregistered node
/// reads "/dev/videoN (deleted)") and its mappings of one, one line each. Either keeps the
/// driver module in use.
std::vector<std::string> videoHandlesOf(pid_t pid) {
  std::vector<std::string> out;
  const std::filesystem::path proc = "/proc/" + std::to_string(pid);
  std::error_code ec;
  std::filesystem::directory_iterator it(proc / "fd", ec);
  for (; !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    std::error_code e;
    const std::string target = std::filesystem::read_symlink(it->path(), e).string();
    if (!e && target.rfind("/dev/video", 0) == 0)
      out.push_back("fd " + it->path().filename().string() + " -> " + target);
  }
  std::ifstream maps(proc / "maps");
  for (std::string line; std::getline(maps, line);)
    if (line.find("/dev/video") != std::string::npos)
      out.push_back("mapping " + line);
  return out;
}

/// `rmmod vivid`: delete_module(2) as rmmod calls it (O_NONBLOCK: EWOULDBLOCK while the module
/// is in use), retried every 100 ms while it is, \a attempts times in all.
bool unloadVivid(int attempts, std::string& error) {
  for (int i = 0; i < attempts; ++i) {
    if (::syscall(SYS_delete_module, "vivid", O_NONBLOCK) == 0)
      return true;
    const int e = errno;
    error = std::string("rmmod vivid: ") + std::strerror(e);
    if (e != EWOULDBLOCK && e != EBUSY)
      return false;
    std::this_thread::sleep_for(100ms);
  }
  error += " (still in use after " + std::to_string(attempts) + " tries, 100 ms apart)";
  return false;
}

/// `modprobe vivid $DIVSNAV_VIVID_OPTS`: the options the guest loaded it with.
bool loadVivid(std::string& error) {
  const char* opts = std::getenv("DIVSNAV_VIVID_OPTS");
  if (opts == nullptr) {
    error = "DIVSNAV_VIVID_OPTS not set: not in the kernel-test guest?";
    return false;
  }
  const std::string command = std::string("modprobe vivid ") + opts;
  const int status = std::system(command.c_str());
  if (status != 0) {
    error = "'" + command + "' failed (status " + std::to_string(status) + ")";
    return false;
  }
  return true;
}

class DivsdGuest : public ::testing::Test {
 protected:
  /// Prints a step with the test's elapsed time.
  void step(const char* what) const {
    std::printf("[%6.1f s] %s\n", std::chrono::duration<double>(Clock::now() - t0_).count(), what);
  }
  void SetUp() override {
    // Ends a test stuck past the VM's budget (420 s, guest.cmake) with the logs, instead of a
    // silent kill. A run takes 70-170 s in the guest (the latter on a loaded host).
    watchdog_ = std::thread([this] {
      std::unique_lock<std::mutex> lock(watchdog_mutex_);
      if (watchdog_cv_.wait_for(lock, 360s, [this] { return watchdog_done_; }))
        return;
      std::printf("WATCHDOG: the test is stuck after 360 s\n");
      if (divsd_ != nullptr)
        std::printf("---- divsd log ----\n%s\n", divsd_->log().c_str());
      std::fflush(stdout);
      std::_Exit(1);
    });
    dir_ = std::filesystem::temp_directory_path() / ("divsd-guest-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::string error;
    step("setup: gpio-sim button, vivid loopback, vcan0, divs-fwsim");
    ASSERT_TRUE(button_.open(error)) << error;
    camera_link_ = dir_ / "camera";
    ASSERT_TRUE(setUpVivid());
    ASSERT_TRUE(can_.start("vcan0", error)) << error;
    firmware_ = std::make_unique<Firmware>(dir_ / "fwsim.log");
    ASSERT_TRUE(firmware_->start());
    // The firmware reports before divsd starts (divsd sends its deadman once, at start).
    const auto end = Clock::now() + 20s;
    while (!can_.pose().valid && Clock::now() < end)
      std::this_thread::sleep_for(20ms);
    ASSERT_TRUE(can_.pose().valid) << "no encoder report from divs-fwsim: " << firmware_->log();
    feeder_ = std::make_unique<FrameFeeder>(out_, can_);
    feeder_->start();
    const auto config = dir_ / "divsd.toml";
    std::ofstream(config) << configText(camera_link_.string());
    step("setup: divsd");
    divsd_ = std::make_unique<DivsdProcess>(dir_ / "divsd");
    ASSERT_TRUE(divsd_->start({"--config", config.string()}, 60s)) << divsd_->log();
  }
  void TearDown() override {
    {
      std::lock_guard<std::mutex> lock(watchdog_mutex_);
      watchdog_done_ = true;
    }
    watchdog_cv_.notify_all();
    if (watchdog_.joinable())
      watchdog_.join();
    if (HasFailure() && divsd_ != nullptr) {
      std::printf("---- divsd log ----\n%s\n---- divs-fwsim log (tail) ----\n%s\n",
                  divsd_->log().c_str(), tail(firmware_->log()).c_str());
      std::printf("feeder: %llu frames, error '%s'\n",
                  static_cast<unsigned long long>(feeder_ ? feeder_->frames() : 0),
                  feeder_ ? feeder_->error().c_str() : "");
    }
    if (divsd_ != nullptr) {
      divsd_->kill(SIGTERM);
      divsd_->wait();
    }
    divsd_.reset();
    feeder_.reset();
    can_.stop();
    firmware_.reset();
    out_.close();
  }
  /// vivid set up as divsd's camera, in this order: the loopback (capture timings and format,
  /// loop video, no OSD: they stay set for divsd; the test then keeps only the output node),
  /// the output node opened for the feeder, and last the camera link to the capture node, as
  /// udev makes /dev/v4l/by-id/... once a new device is set up: divsd may open the camera from
  /// then on, and vivid refuses the capture timings while divsd streams. After a `modprobe`
  /// the nodes may take a moment to appear: retried for up to 5 s.
  ::testing::AssertionResult setUpVivid() {
    bool loop = false;
    for (int i = 0; i < 50 && !(loop = loop_.open(V4L2_PIX_FMT_GREY)); ++i)
      std::this_thread::sleep_for(100ms);
    if (!loop)
      return ::testing::AssertionFailure() << "vivid loopback: " << loop_.error();
    camera_path_ = loop_.capturePath();
    loop_.close();
    if (!out_.open(V4L2_PIX_FMT_GREY))
      return ::testing::AssertionFailure() << "vivid output: " << out_.error();
    std::error_code ec;
    std::filesystem::remove(camera_link_, ec);
    std::filesystem::create_symlink(camera_path_, camera_link_, ec);
    if (ec)
      return ::testing::AssertionFailure()
             << "symlink " << camera_link_ << " -> " << camera_path_ << ": " << ec.message();
    return ::testing::AssertionSuccess();
  }
  static std::string tail(const std::string& s) {
    return s.size() > 3000 ? s.substr(s.size() - 3000) : s;
  }
  DivsdProcess& d() { return *divsd_; }
  std::optional<json> waitMode(const std::string& mode, std::chrono::seconds timeout) {
    return d().waitFor([&mode](const json& s) { return s["mode"] == mode; }, timeout);
  }
  /// Back to the route's start (the wheels stopped first), replay started, moving.
  void startReplayFromTheStart(double yaw_rad = 0.0) {
    std::this_thread::sleep_for(500ms);  // divsd's zero set-points have stopped the wheels
    can_.resetPose(yaw_rad);
    // Only frames of the start in divsd's camera queue and estimation stage (under TCG the
    // capture lags by a few frames) before the replay starts.
    std::this_thread::sleep_for(2s);
    const CommandResult start = d().ctl({"replay", "start", "latest"});
    ASSERT_EQ(start.exit_code, 0) << start.err;
    ASSERT_TRUE(d().waitFor(
        [](const json& s) { return s["mode"] == "replaying" && s["progress_m"] > 0.3; }, 60s))
        << d().status().dump();
  }
  /// After \a onset_ns (the cause's start) divsd's set-points turn zero within \a within_ms
  /// and stay zero; they were moving the robot just before.
  void expectZeroSetpointsAfter(std::int64_t onset_ns, std::int64_t before_ns, int within_ms) {
    std::this_thread::sleep_for(1s);  // a second of zero set-points to look at
    const std::vector<ObservedSetpoint> sps = can_.setpointsSince(before_ns);
    bool moving_before = false;
    std::int64_t first_zero = -1;
    int after_zero = 0;
    for (const ObservedSetpoint& s : sps) {
      if (s.t_ns < onset_ns) {
        moving_before = moving_before || !s.zero();
        continue;
      }
      if (first_zero < 0) {
        if (s.zero())
          first_zero = s.t_ns;
        continue;
      }
      ++after_zero;
      EXPECT_TRUE(s.zero()) << "a non-zero set-point " << (s.t_ns - first_zero) / 1'000'000
                            << " ms after the first zero: " << s.left_rad_s << " / "
                            << s.right_rad_s;
    }
    EXPECT_TRUE(moving_before) << "divsd was not driving before the fault";
    ASSERT_GE(first_zero, 0) << "no zero set-point after the fault's onset";
    EXPECT_LE((first_zero - onset_ns) / 1'000'000, within_ms);
    EXPECT_GT(after_zero, 10) << "divsd keeps sending zero set-points in fault";
  }

  const Clock::time_point t0_ = Clock::now();
  std::thread watchdog_;
  std::mutex watchdog_mutex_;
  std::condition_variable watchdog_cv_;
  bool watchdog_done_ = false;
  std::filesystem::path dir_;
  Button button_;
  VividLoopback loop_;
  VividOutput out_;
  std::string camera_path_;            ///< vivid's capture node
  std::filesystem::path camera_link_;  ///< divsd's [camera] device: a link to camera_path_
  CanSide can_;
  std::unique_ptr<Firmware> firmware_;
  std::unique_ptr<FrameFeeder> feeder_;
  std::unique_ptr<DivsdProcess> divsd_;
};

TEST_F(DivsdGuest, TeachesWithTheButtonReplaysAndStopsOnCameraUnplugAndCanSilence) {
  auto elapsed = [this] { return std::chrono::duration<double>(Clock::now() - t0_).count(); };
  // GIVEN divsd idle on the real devices
  const json idle = d().status();
  ASSERT_EQ(idle["mode"], "idle") << idle.dump();
  ASSERT_TRUE(idle["faults"].empty()) << idle.dump();

  step("teach");
  // WHEN the button is pressed THEN divsd teaches; the operator drives ~1.5 m straight
  ASSERT_TRUE(button_.shortPress());
  ASSERT_TRUE(waitMode("teaching", 20s)) << d().log();
  can_.resetPose();
  can_.setOperator(true, kTeachWheelRadS, kTeachWheelRadS);
  const auto drive_end = Clock::now() + 60s;
  while (can_.pose().x_m < kTeachLengthM && Clock::now() < drive_end)
    std::this_thread::sleep_for(20ms);
  can_.setOperator(false, 0, 0);
  ASSERT_GE(can_.pose().x_m, kTeachLengthM) << "the firmware model did not drive";
  std::this_thread::sleep_for(1500ms);  // the deadman stops the wheels
  const double driven_m = can_.pose().x_m;
  EXPECT_EQ(d().status()["mode"], "teaching") << d().log();
  // AND pressed again THEN the route is saved, complete, as long as the drive
  ASSERT_TRUE(button_.shortPress());
  ASSERT_TRUE(waitMode("idle", 20s)) << d().log();
  const CommandResult list = d().ctl({"routes", "list", "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const json routes = json::parse(list.out, nullptr, false);
  ASSERT_TRUE(routes.is_array() && routes.size() == 1) << list.out;
  EXPECT_EQ(routes[0]["complete"], true) << list.out;
  const double length_m = routes[0]["length_m"].get<double>();
  EXPECT_NEAR(length_m, driven_m, 0.1) << list.out;
  std::printf("[%.1f s] taught %.3f m (driven %.3f m), %llu frames fed\n", elapsed(), length_m,
              driven_m, static_cast<unsigned long long>(feeder_->frames()));

  step("replay");
  // WHEN the route is replayed from its start
  ASSERT_NO_FATAL_FAILURE(startReplayFromTheStart());
  const auto done =
      d().waitFor([](const json& s) { return s["mode"] == "idle" || s["mode"] == "fault"; }, 120s);
  ASSERT_TRUE(done) << d().log();
  EXPECT_EQ((*done)["mode"], "idle") << done->dump() << d().log();
  EXPECT_DOUBLE_EQ((*done)["progress_m"].get<double>(), (*done)["route_length_m"].get<double>());
  std::this_thread::sleep_for(500ms);
  const CanSide::Pose end = can_.pose();
  EXPECT_NEAR(end.x_m, length_m, 0.15) << "replay ended away from the route's end";
  // THEN it drives the route to its end, straight: it needs usable DiVS estimates from the
  // camera all along (none for low_confidence_distance, 1.5 m, is a fault) and they must not
  // steer it off the taught line.
  const double min_yaw_deg = end.min_yaw_rad * 180.0 / M_PI;
  const double end_yaw_deg = end.yaw_rad * 180.0 / M_PI;
  EXPECT_LT(std::abs(end_yaw_deg), 1.0);
  EXPECT_GT(min_yaw_deg, -1.0);
  EXPECT_LT(std::abs(end.y_m), 0.05);
  std::printf("[%.1f s] replayed: end at x %.3f m, y %.3f m, yaw %.2f deg (min %.2f); status %s\n",
              elapsed(), end.x_m, end.y_m, end_yaw_deg, min_yaw_deg, done->dump().c_str());

  step("camera unplug");
  // WHEN the camera goes away mid-replay: vivid's Disconnect first, the driver-side unplug (its
  // nodes leave /dev and every call on an open one answers ENODEV; the module itself cannot be
  // removed while divsd has the node open), and the camera link goes as udev's would
  // THEN camera_stale, zero set-points
  ASSERT_NO_FATAL_FAILURE(startReplayFromTheStart());
  feeder_->pause();
  const std::int64_t before = nowNs() - 500'000'000;
  const std::int64_t unplug = nowNs();
  ASSERT_TRUE(out_.setControl("Disconnect", 0)) << out_.error();
  std::filesystem::remove(camera_link_);
  const auto fault = d().waitFor(
      [](const json& s) { return s["mode"] == "fault" && hasFault(s, "camera_stale"); }, 30s);
  ASSERT_TRUE(fault) << d().status().dump() << d().log();
  expectZeroSetpointsAfter(unplug + std::int64_t{kCameraStaleMs} * 1'000'000, before, 600);
  const auto zeroed = d().waitFor(
      [](const json& s) { return !s["last_fault"]["zero_command_after_ms"].is_null(); }, 10s);
  ASSERT_TRUE(zeroed);
  // 100 ms is the target ([safety] zero_command_deadline_ms); 150 ms more for TCG stalls.
  EXPECT_LE((*zeroed)["last_fault"]["zero_command_after_ms"].get<double>(), 250.0)
      << zeroed->dump();
  EXPECT_EQ(d().status()["mode"], "fault") << "the camera came back by itself";

  step("camera driver unloaded");
  // AND divsd has let go of the dead node (it closes the camera on the read error, then tries
  // the link again once a second), the test has closed its own, and the module is unloaded.
  // (Once the last user of its dead nodes is gone, vivid registers them again — unlike a USB
  // camera; without the link nothing opens them before the rmmod.)
  out_.close();
  const pid_t divsd_pid = pidOf(DIVSD_PATH);
  ASSERT_GT(divsd_pid, 0) << "no process runs " << DIVSD_PATH;
  const std::int64_t released_from = nowNs();
  std::vector<std::string> held = videoHandlesOf(divsd_pid);
  for (int i = 0; i < 100 && !held.empty(); ++i) {
    std::this_thread::sleep_for(100ms);
    held = videoHandlesOf(divsd_pid);
  }
  ASSERT_TRUE(held.empty()) << "divsd still holds the dead camera 10 s after the test let go: "
                            << ::testing::PrintToString(held);
  ASSERT_TRUE(videoHandlesOf(::getpid()).empty())
      << ::testing::PrintToString(videoHandlesOf(::getpid()));
  const double release_wait_s = static_cast<double>(nowNs() - released_from) * 1e-9;
  std::string error;
  ASSERT_TRUE(unloadVivid(50, error)) << error;
  // THEN the driver is gone with its nodes, and divsd stays in fault for 2 s, sending zero
  // set-points, still running (it keeps trying the camera)
  EXPECT_FALSE(std::filesystem::exists("/sys/module/vivid"));
  EXPECT_FALSE(std::filesystem::exists(camera_path_)) << camera_path_ << " after rmmod vivid";
  const std::int64_t unloaded = nowNs();
  const auto gone_end = Clock::now() + 2s;
  while (Clock::now() < gone_end) {
    const json g = d().status();
    ASSERT_TRUE(g["mode"] == "fault" && hasFault(g, "camera_stale")) << g.dump();
    std::this_thread::sleep_for(200ms);
  }
  ASSERT_TRUE(d().alive()) << d().log();
  const std::vector<ObservedSetpoint> gone_sps = can_.setpointsSince(unloaded);
  EXPECT_GT(gone_sps.size(), 20u) << "divsd keeps sending zero set-points in fault";
  int moving = 0;
  for (const ObservedSetpoint& sp : gone_sps)
    moving += sp.zero() ? 0 : 1;
  EXPECT_EQ(moving, 0) << "non-zero set-points while the camera driver was unloaded";

  step("camera driver loaded again");
  // AND the module is loaded again (modprobe vivid $DIVSNAV_VIVID_OPTS: a new device, the same
  // node names) and set up as at the start, its link made, the frames fed again
  // THEN divsd reopens the camera by itself: the replay waits paused
  ASSERT_TRUE(loadVivid(error)) << error;
  ASSERT_TRUE(setUpVivid());
  const std::int64_t plugged = nowNs();
  feeder_->resume();
  ASSERT_TRUE(waitMode("paused", 60s)) << d().status().dump() << d().log();
  std::printf(
      "[%.1f s] camera unplug: vivid free %.1f s after the test closed it, paused %.1f s after "
      "the replug; %s\n",
      elapsed(), release_wait_s, static_cast<double>(nowNs() - plugged) * 1e-9,
      fault->dump().c_str());
  const CommandResult stop = d().ctl({"replay", "stop"});
  ASSERT_EQ(stop.exit_code, 0) << stop.err;
  ASSERT_TRUE(waitMode("idle", 10s));

  step("CAN silence");
  // WHEN the CAN goes silent mid-replay (the firmware model killed) THEN heartbeat_lost or
  // odometry_stale, and every set-point divsd puts on the bus from then on is zero
  ASSERT_NO_FATAL_FAILURE(startReplayFromTheStart());
  const std::int64_t before_kill = nowNs() - 500'000'000;
  const std::int64_t kill = nowNs();
  firmware_->kill(SIGKILL);
  const auto silent = d().waitFor(
      [](const json& s) {
        return s["mode"] == "fault" &&
               (hasFault(s, "odometry_stale") || hasFault(s, "heartbeat_lost"));
      },
      30s);
  ASSERT_TRUE(silent) << d().status().dump() << d().log();
  expectZeroSetpointsAfter(
      kill + std::int64_t{std::min(kOdometryStaleMs, kHeartbeatTimeoutMs)} * 1'000'000, before_kill,
      600);
  const json s = d().status();
  EXPECT_LE(s["last_fault"]["zero_command_after_ms"].get<double>(), 250.0) << s.dump();
  EXPECT_TRUE(hasFault(s, "heartbeat_lost")) << s.dump();
  step("firmware back");
  // AND when the firmware is back THEN divsd recovers to paused
  can_.forgetCounts();
  ASSERT_TRUE(firmware_->start());
  ASSERT_TRUE(waitMode("paused", 60s)) << d().status().dump() << d().log();
  std::printf("[%.1f s] CAN silence: %s\n", elapsed(), silent->dump().c_str());
  EXPECT_EQ(feeder_->error(), "");
}

}  // namespace
}  // namespace divsnav::test
