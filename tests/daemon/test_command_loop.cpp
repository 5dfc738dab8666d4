// The command loop on its own thread, on CLOCK_MONOTONIC, against a recording CAN bus: the
// modes, the refusals, the zero set-point after a fault and the recovery rules.

#include <gtest/gtest.h>
#include <pthread.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "command_loop.h"
#include "divsnav/common/clock.h"
#include "divsnav/core/units.h"
#include "divsnav/hardware/clock.h"
#include "divsnav_can.h"
#include "route_test_util.h"

namespace divsnav::daemon {
namespace {

using msg::FaultKind;
using msg::Mode;
using namespace std::chrono_literals;

/// A bus that records what is written to it (set-points with their time).
class RecordingBus final : public hw::CanBus {
 public:
  struct Written {
    std::int64_t time_ns;
    hw::CanFrame frame;
  };
  hw::Status configure() override { return hw::Status::kOk; }
  hw::Status activate() override { return hw::Status::kOk; }
  hw::Status read(hw::CanFrame&, int) override { return hw::Status::kTimeout; }
  hw::Status write(const hw::CanFrame& frame) override {
    std::lock_guard lock(mutex_);
    written_.push_back({clock_.nowNs(), frame});
    return hw::Status::kOk;
  }
  hw::Status deactivate() override { return hw::Status::kOk; }
  void cleanup() override {}
  const std::string& lastError() const override { return error_; }

  /// Set-points (SET_WHEEL_VELOCITY) written at or after \a since_ns.
  std::vector<Written> setpoints(std::int64_t since_ns = 0) {
    std::lock_guard lock(mutex_);
    std::vector<Written> out;
    for (const Written& w : written_) {
      if ((w.frame.id & DIVSNAV_CAN_COMMAND_MASK) == DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY &&
          w.time_ns >= since_ns) {
        out.push_back(w);
      }
    }
    return out;
  }

 private:
  hw::MonotonicClock clock_;
  std::mutex mutex_;
  std::vector<Written> written_;
  std::string error_;
};

/// The loop on a thread, and a feeder thread that keeps the link and the camera fresh unless
/// told otherwise.
class CommandLoopHarness {
 public:
  explicit CommandLoopHarness(bool auto_recover = true, const nav::NavParams& nav = {},
                              const nav::Route* route = nullptr)
      : routes_{route, nullptr},
        sender_(bus_, hw::MotorControllerConfig{}, msg::RobotGeometry{}),
        loop_(channels_, clock_, sender_, routes_) {
    CommandLoopConfig config;
    config.auto_recover = auto_recover;
    config.nav = nav;
    config.limits.startup_grace_ns = 200'000'000;
    EXPECT_EQ(loop_.configure(config), std::nullopt);
    feeder_ = std::thread([this] { feed(); });
    thread_ = std::thread([this] { loop_.run(); });
  }
  ~CommandLoopHarness() {
    channels_.stop = true;
    channels_.command_bell.ring();
    thread_.join();
    feeding_ = false;
    feeder_.join();
  }

  ModeReply request(ModeRequest::Kind kind, const char* name = "") {
    ModeRequest r;
    r.kind = kind;
    r.name = makeRouteName(name);
    return request(r);
  }
  /// Sends \a r (its id set here); with \a answer_start also answers a replay start as the
  /// estimation thread does once it has taken the route.
  ModeReply request(ModeRequest r, bool answer_start = false) {
    r.id = ++next_id_;
    EXPECT_TRUE(channels_.requests.tryPush(r));
    channels_.command_bell.ring();
    if (answer_start) {
      EstimationCommand c;
      for (int i = 0; i < 1000 && !channels_.estimation_commands.tryPop(c); ++i) {
        std::this_thread::sleep_for(1ms);
      }
      EXPECT_EQ(c.kind, EstimationCommand::Kind::kStartReplay);
      EstimationOutput started;
      started.kind = EstimationOutput::Kind::kReplayStarted;
      EXPECT_TRUE(channels_.estimates.tryPush(started));
      channels_.command_bell.ring();
    }
    ModeReply reply;
    for (int i = 0; i < 1000; ++i) {
      if (channels_.replies.tryPop(reply)) {
        EXPECT_EQ(reply.id, r.id);
        return reply;
      }
      std::this_thread::sleep_for(1ms);
    }
    ADD_FAILURE() << "no reply";
    return reply;
  }
  StatusSnapshot status() {
    StatusSnapshot s;
    (void)channels_.status.read(s);
    return s;
  }
  bool waitForMode(Mode mode, std::chrono::milliseconds timeout = 2000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (status().mode == mode) {
        return true;
      }
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }
  /// The driving stage's latest feedback (what the estimation thread reads).
  msg::DrivingFeedback feedback() {
    msg::DrivingFeedback f;
    (void)channels_.feedback.read(f);
    return f;
  }
  std::vector<EstimationCommand> estimationCommands() {
    std::vector<EstimationCommand> out;
    EstimationCommand c;
    while (channels_.estimation_commands.tryPop(c)) {
      out.push_back(c);
    }
    return out;
  }

  RecordingBus bus_;
  std::atomic<bool> camera_alive_{true};
  std::atomic<bool> heartbeat_alive_{true};
  std::atomic<bool> odometry_{true};
  hw::MonotonicClock clock_;

 private:
  void feed() {
    LinkState link;
    while (feeding_) {
      const std::int64_t now = clock_.nowNs();
      if (camera_alive_) {
        channels_.last_frame_ns = now;
      }
      if (heartbeat_alive_) {
        link.last_heartbeat_ns = now;
      }
      if (odometry_) {
        link.last_encoder_ns = now;
        link.odometry.timestamp_ns = now;
        link.odometry_samples += 1;
      }
      channels_.link.write(link);
      std::this_thread::sleep_for(5ms);
    }
  }

  std::array<const nav::Route*, 2> routes_{};
  Channels channels_;
  hw::WheelCommandSender sender_;
  CommandLoop loop_;
  std::uint64_t next_id_ = 0;
  std::atomic<bool> feeding_{true};
  std::thread feeder_;
  std::thread thread_;
};

TEST(CommandLoop, IdleSendsZeroSetPointsAtTheConfiguredRate) {
  CommandLoopHarness h;
  std::this_thread::sleep_for(500ms);
  const auto points = h.bus_.setpoints();
  // 50 Hz over 0.5 s: about 25 set-points, all zero.
  EXPECT_GE(points.size(), 20U);
  EXPECT_LE(points.size(), 30U);
  for (const auto& p : points) {
    divsnav_can_set_wheel_velocity v{};
    ASSERT_TRUE(divsnav_can_unpack_set_wheel_velocity(&v, p.frame.data.data(), p.frame.dlc));
    EXPECT_EQ(v.left_rad_s, 0.0F);
    EXPECT_EQ(v.right_rad_s, 0.0F);
  }
  EXPECT_EQ(h.status().mode, Mode::kIdle);
  EXPECT_NEAR(h.status().rate_hz, 50.0, 1e-9);
}

TEST(CommandLoop, RefusesWhatTheModeDoesNotAllow) {
  CommandLoopHarness h;
  std::this_thread::sleep_for(100ms);  // the feeder has published odometry
  EXPECT_STREQ(h.request(ModeRequest::Kind::kStopTeach).reason, "not teaching");
  EXPECT_STREQ(h.request(ModeRequest::Kind::kPause).reason, "not replaying");
  EXPECT_STREQ(h.request(ModeRequest::Kind::kResume).reason, "not paused");
  EXPECT_STREQ(h.request(ModeRequest::Kind::kStopReplay).reason, "no replay to stop");
  EXPECT_STREQ(h.request(ModeRequest::Kind::kRecover).reason, "no fault to recover from");
  ModeRequest::Kind start = ModeRequest::Kind::kStartReplay;
  EXPECT_STREQ(h.request(start).reason, "the route is empty");
}

TEST(CommandLoop, TeachingListensAndSendsNothing) {
  CommandLoopHarness h;
  std::this_thread::sleep_for(100ms);
  const ModeReply r = h.request(ModeRequest::Kind::kStartTeach, "hall");
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.mode, Mode::kTeaching);
  const auto commands = h.estimationCommands();
  ASSERT_EQ(commands.size(), 1U);
  EXPECT_EQ(commands[0].kind, EstimationCommand::Kind::kStartTeach);
  EXPECT_STREQ(commands[0].name.data(), "hall");
  const std::int64_t since = h.clock_.nowNs() + 30'000'000;
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(h.bus_.setpoints(since).empty()) << "the operator drives while teaching";
  EXPECT_STREQ(h.request(ModeRequest::Kind::kStartTeach, "again").reason,
               "busy: stop the current teach or replay first");
  ASSERT_TRUE(h.request(ModeRequest::Kind::kStopTeach).ok);
  const auto stop = h.estimationCommands();
  ASSERT_EQ(stop.size(), 1U);
  EXPECT_EQ(stop[0].kind, EstimationCommand::Kind::kStopTeach);
  EXPECT_TRUE(stop[0].complete);
}

TEST(CommandLoop, CameraStaleDuringTeachStopsWithinTheDeadlineAndEndsTheTeachInterrupted) {
  CommandLoopHarness h;
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(h.request(ModeRequest::Kind::kStartTeach, "hall").ok);
  (void)h.estimationCommands();
  h.camera_alive_ = false;
  ASSERT_TRUE(h.waitForMode(Mode::kFault));
  std::this_thread::sleep_for(100ms);
  const StatusSnapshot s = h.status();
  ASSERT_TRUE(s.have_last_fault);
  EXPECT_EQ(s.last_fault_kind, FaultKind::kCameraStale);
  EXPECT_TRUE(s.faults[static_cast<std::size_t>(FaultKind::kCameraStale)].active);
  EXPECT_GE(s.last_fault_zero_after_ms, 0.0);
  EXPECT_LE(s.last_fault_zero_after_ms, 100.0);
  // The zero set-point is on the bus, after the onset.
  const std::int64_t onset = s.faults[0].since_ns;
  const auto after = h.bus_.setpoints(onset);
  ASSERT_FALSE(after.empty());
  EXPECT_LE(after.front().time_ns - onset, 100'000'000);
  const auto commands = h.estimationCommands();
  ASSERT_EQ(commands.size(), 1U);
  EXPECT_EQ(commands[0].kind, EstimationCommand::Kind::kStopTeach);
  EXPECT_FALSE(commands[0].complete);
  // Back: recovered by itself (auto) to idle, never to teaching.
  h.camera_alive_ = true;
  ASSERT_TRUE(h.waitForMode(Mode::kIdle));
}

TEST(CommandLoop, RecoveryOnCommandWaitsForTheCauseAndTheCommand) {
  CommandLoopHarness h(/*auto_recover=*/false);
  std::this_thread::sleep_for(100ms);
  h.heartbeat_alive_ = false;
  ASSERT_TRUE(h.waitForMode(Mode::kFault));
  EXPECT_EQ(h.status().last_fault_kind, FaultKind::kHeartbeatLost);
  EXPECT_STREQ(h.request(ModeRequest::Kind::kRecover).reason, "the fault's cause is still there");
  EXPECT_STREQ(h.request(ModeRequest::Kind::kStartTeach, "x").reason,
               "busy: stop the current teach or replay first");
  h.heartbeat_alive_ = true;
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(h.status().mode, Mode::kFault) << "no automatic recovery when configured so";
  const ModeReply r = h.request(ModeRequest::Kind::kRecover);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.mode, Mode::kIdle);
}

TEST(CommandLoop, AReplayStartsWithTheStartChecksHeadingInTheDriftFilter) {
  // GIVEN continuous mode steered by the drift filter, which takes the start check's heading
  // as its first reading (σ 2°), and a route
  nav::NavParams nav;
  nav.mode = nav::ControlMode::kContinuous;
  nav.filter_start_heading_std_deg = 2.0;
  const nav::Route route = test::makeRoute(40);
  for (const bool checked : {true, false}) {
    SCOPED_TRACE(checked ? "checked" : "unchecked");
    CommandLoopHarness h(true, nav, &route);
    std::this_thread::sleep_for(100ms);  // the feeder has published odometry
    // WHEN a replay starts that the start check found 10° right of the route's start heading
    // (the control thread's request carries it), or one the check did not measure
    ModeRequest r;
    r.kind = ModeRequest::Kind::kStartReplay;
    r.route_slot = 0;
    r.has_start_heading = checked;
    r.start_heading_rad = -10.0 * core::kRadPerDeg;
    const ModeReply reply = h.request(r, true);
    ASSERT_TRUE(reply.ok) << reply.reason;
    EXPECT_EQ(reply.mode, Mode::kReplaying);
    // THEN the driving stage's filter starts from that heading (and the floor's reference with
    // it), or from ψ = 0 when unmeasured
    const msg::DrivingFeedback f = h.feedback();
    EXPECT_TRUE(f.running);
    if (checked) {
      // The filter starts at −10°; by the time the feedback is read the loop has already
      // steered back towards the path for a few cycles (how many depends on the machine's
      // load), which only brings ψ nearer 0, never past it this soon.
      EXPECT_LT(f.filter.heading_rad, 0.0);
      EXPECT_GE(f.filter.heading_rad, -10.5 * core::kRadPerDeg);
      EXPECT_LT(f.filter.heading_std_rad, 2.0 * core::kRadPerDeg);
      EXPECT_GT(f.heading_offset_target_rad, 0.0);
    } else {
      EXPECT_EQ(f.filter.heading_rad, 0.0);
      EXPECT_EQ(f.heading_offset_target_rad, 0.0);
    }
    const ModeReply stop = h.request(ModeRequest::Kind::kStopReplay);
    EXPECT_TRUE(stop.ok) << stop.reason;
  }
}

TEST(CommandLoop, StartsNothingWithoutOdometry) {
  CommandLoopHarness h;
  h.odometry_ = false;
  // The harness's first link states count samples; a fresh loop sees < 2 only before them,
  // so check the rule through a fault instead: odometry stale refuses a teach.
  ASSERT_TRUE(h.waitForMode(Mode::kFault));
  EXPECT_EQ(h.status().last_fault_kind, FaultKind::kOdometryStale);
  EXPECT_STREQ(h.request(ModeRequest::Kind::kStartTeach, "x").reason,
               "busy: stop the current teach or replay first");
}

/// A simulated clock its world holds back: nowNs() stands still while CLOCK_MONOTONIC runs on,
/// so every deadline's wall time (here the deadline read as CLOCK_MONOTONIC ns, long past) is
/// behind the wall clock before the clock reaches it.
class HeldClock final : public hw::Clock {
 public:
  [[nodiscard]] std::int64_t nowNs() const override { return kNowNs; }
  void sleepUntil(std::int64_t /*deadline_ns*/) override {}
  [[nodiscard]] std::int64_t monotonicDeadlineNs(std::int64_t deadline_ns) const override {
    return deadline_ns;
  }
  static constexpr std::int64_t kNowNs = 1'000'000'000;
};

TEST(CommandLoop, WaitsRatherThanSpinsWhileItsClockIsHeldBack) {
  ASSERT_LT(HeldClock::kNowNs + 100'000'000, common::monotonicNowNs());
  Channels channels;
  HeldClock clock;
  RecordingBus bus;
  hw::WheelCommandSender sender(bus, hw::MotorControllerConfig{}, msg::RobotGeometry{});
  const std::array<const nav::Route*, 2> routes{};
  CommandLoop loop(channels, clock, sender, routes);
  ASSERT_EQ(loop.configure(CommandLoopConfig{}), std::nullopt);
  std::thread thread([&] { loop.run(); });
  clockid_t cpu_clock{};
  ASSERT_EQ(pthread_getcpuclockid(thread.native_handle(), &cpu_clock), 0);
  const auto cpuNs = [&cpu_clock] {
    timespec t{};
    (void)clock_gettime(cpu_clock, &t);
    return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
  };
  std::this_thread::sleep_for(50ms);  // past the first period
  const std::int64_t cpu0_ns = cpuNs();
  const std::uint64_t looks0 = channels.heartbeats.command.load();
  std::this_thread::sleep_for(200ms);
  const std::int64_t busy_ns = cpuNs() - cpu0_ns;
  const std::uint64_t looks = channels.heartbeats.command.load() - looks0;
  channels.stop = true;
  channels.command_bell.ring();
  thread.join();
  // One look per kHeldClockPollNs, a few µs each: a small share of one CPU. Waiting until the
  // past deadline's wall time instead returns at once, and the loop spins: all of it.
  EXPECT_LT(busy_ns, 200'000'000 / 4) << looks << " looks";
  EXPECT_LE(looks, 200'000'000 / hw::Clock::kHeldClockPollNs + 100);
  EXPECT_GE(looks, 10U);
  // The clock never reached the first period's end: one tick at the start, and the last
  // zero set-point when the loop ends.
  EXPECT_LE(bus.setpoints().size(), 2U);
}

}  // namespace
}  // namespace divsnav::daemon
