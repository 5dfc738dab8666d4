#pragma once

// The daemon's side of the live robot on real threads, for the live-robot tests: a CAN
// receive thread (hw::OdometryReceiver), a 50 Hz command loop (hw::WheelCommandSender on the
// live clock) and a camera thread, publishing what they see through atomics only (no
// allocation, no lock), as the daemon's threads would.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "divsnav/hardware/odometry_receiver.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "divsnav/nav/wheel_odometry.h"
#include "divsnav/sim/live_robot.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::sim::test {

/// A 1 m corridor route with a small camera: cheap to render at K × 30 fps.
inline Scenario smallScenario(double route_m = 1.0) {
  const std::string text =
      "name = \"live\"\n[world]\npreset = \"corridor\"\nseed = 1\n"
      "[camera]\nwidth = 160\nheight = 120\nfps = 30.0\n"
      "[route]\nlength_m = " +
      std::to_string(route_m) + "\n[teach]\nspeed_mps = 0.3\n";
  std::string error;
  std::optional<Scenario> s = parseScenario(text, "live.toml", &error);
  EXPECT_TRUE(s) << error;
  return s ? *s : Scenario{};
}

inline std::unique_ptr<LiveRobot> startRobot(const Scenario& s, double speed) {
  std::string error;
  std::unique_ptr<LiveRobot> robot = LiveRobot::create(s, speed, &error);
  EXPECT_TRUE(robot) << error;
  if (robot) {
    const std::optional<std::string> e = robot->start();
    EXPECT_FALSE(e) << *e;
  }
  return robot;
}

/// Sleeps for \a seconds of the robot's simulated time.
inline void simSleep(LiveRobot& robot, double seconds) {
  robot.clock().sleepUntil(robot.clock().nowNs() + static_cast<std::int64_t>(seconds * 1e9));
}

/// Waits (simulated time) until \a done() or \a timeout_s passes. \return done().
template <typename Done>
bool simWaitFor(LiveRobot& robot, double timeout_s, Done&& done) {
  const std::int64_t end = robot.clock().nowNs() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (!done()) {
    if (robot.clock().nowNs() >= end) {
      return done();
    }
    simSleep(robot, 0.01);
  }
  return true;
}

/// The CAN receive thread and the command loop, as the daemon runs them.
class Host {
 public:
  explicit Host(LiveRobot& robot, const msg::RobotGeometry& geometry)
      : robot_(robot),
        receiver_(robot.bus(), hw::MotorControllerConfig{}, nav::WheelOdometryConfig{geometry}),
        sender_(robot.bus(), hw::MotorControllerConfig{}, geometry) {
    EXPECT_EQ(robot.bus().configure(), hw::Status::kOk);
    EXPECT_EQ(robot.bus().activate(), hw::Status::kOk);
  }
  ~Host() { stop(); }

  void start() {
    reader_ = std::thread([this] { readLoop(); });
    writer_ = std::thread([this] { writeLoop(); });
  }
  void stop() {
    stop_.store(true);
    if (reader_.joinable()) {
      reader_.join();
    }
    if (writer_.joinable()) {
      writer_.join();
    }
  }
  /// The command loop sends this twist from now on (m/s, rad/s).
  void command(double linear_mps, double angular_radps = 0.0) {
    angular_.store(angular_radps);
    linear_.store(linear_mps);
  }
  void sending(bool on) { sending_.store(on); }

  std::atomic<std::uint64_t> samples{0};
  std::atomic<std::uint64_t> heartbeats{0};
  std::atomic<std::uint64_t> encoder_positions{0};
  std::atomic<std::uint64_t> observed_setpoints{0};
  std::atomic<double> observed_left_radps{0.0};
  std::atomic<std::uint64_t> error_frames{0};
  std::atomic<int> health{static_cast<int>(hw::MotorControllerHealth::kNeverHeard)};
  std::atomic<double> distance_m{0.0};
  std::atomic<std::uint64_t> writes_ok{0};
  std::atomic<std::uint64_t> writes_failed{0};
  std::atomic<std::uint64_t> stale_polls{0};    ///< polls that found the encoders or heartbeat lost
  std::atomic<std::uint64_t> future_stamps{0};  ///< frames stamped after the clock's now
  std::atomic<std::uint64_t> backwards_stamps{0};  ///< odometry stamps that went backwards

 private:
  void readLoop() {
    std::int64_t last_stamp = 0;
    while (!stop_.load()) {
      const std::size_t n = receiver_.poll(20);
      const std::int64_t now = robot_.clock().nowNs();
      const hw::MotorControllerReceiver& rx = receiver_.receiver();
      if (n > 0) {
        const msg::Odometry& odo = receiver_.latest();
        if (odo.timestamp_ns > now) {
          future_stamps.fetch_add(1);
        }
        if (odo.timestamp_ns < last_stamp) {
          backwards_stamps.fetch_add(1);
        }
        last_stamp = odo.timestamp_ns;
        distance_m.store(odo.distance_m);
      }
      samples.store(receiver_.samples());
      heartbeats.store(rx.stats().heartbeats);
      encoder_positions.store(rx.stats().encoder_positions);
      observed_setpoints.store(rx.stats().observed_setpoints);
      observed_left_radps.store(rx.observedSetpoint().wheel_speed_radps.left);
      error_frames.store(rx.stats().error_frames);
      const hw::MotorControllerHealth h = receiver_.health(now);
      if (h == hw::MotorControllerHealth::kEncoderLost ||
          h == hw::MotorControllerHealth::kHeartbeatLost) {
        stale_polls.fetch_add(1);
      }
      health.store(static_cast<int>(h));
    }
  }
  void writeLoop() {
    hw::Clock& clock = robot_.clock();
    std::int64_t next = clock.nowNs();
    while (!stop_.load()) {
      next += 20'000'000;  // 50 Hz
      clock.sleepUntil(next);
      if (!sending_.load()) {
        continue;
      }
      const msg::Twist twist{linear_.load(), angular_.load()};
      const std::int64_t now = clock.nowNs();
      if (sender_.send(msg::VelocityCommand{now, twist, msg::CommandSource::kReplay}, now) ==
          hw::Status::kOk) {
        writes_ok.fetch_add(1);
      } else {
        writes_failed.fetch_add(1);
      }
    }
  }

  LiveRobot& robot_;
  hw::OdometryReceiver receiver_;
  hw::WheelCommandSender sender_;
  std::thread reader_;
  std::thread writer_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> sending_{true};
  std::atomic<double> linear_{0.0};
  std::atomic<double> angular_{0.0};
};

/// The capture thread: reads frames and checks them as it goes.
class Capture {
 public:
  explicit Capture(LiveRobot& robot) : robot_(robot) {
    EXPECT_EQ(robot.camera().configure(), hw::Status::kOk);
    EXPECT_EQ(robot.camera().activate(), hw::Status::kOk);
  }
  ~Capture() { stop(); }
  void start() {
    thread_ = std::thread([this] { loop(); });
  }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) {
      thread_.join();
    }
  }

  std::atomic<std::uint64_t> frames{0};
  std::atomic<std::uint64_t> blank_frames{0};  ///< every pixel 0
  std::atomic<std::uint64_t> flat_frames{0};   ///< every pixel the same
  std::atomic<std::uint64_t> out_of_order{0};  ///< timestamp or sequence not increasing
  std::atomic<std::uint64_t> future_stamps{0};
  std::atomic<std::int64_t> last_timestamp_ns{0};
  std::atomic<std::int64_t> min_gap_ns{INT64_MAX};
  std::atomic<std::int64_t> max_gap_ns{0};
  std::atomic<std::int64_t> last_blank_ns{0};
  std::atomic<std::int64_t> size_mismatch{0};

 private:
  void loop() {
    hw::Camera& camera = robot_.camera();
    std::int64_t last_ts = 0;
    std::uint64_t last_seq = 0;
    bool first = true;
    while (!stop_.load()) {
      hw::CameraFrame frame{};
      if (camera.read(frame, 50) != hw::Status::kOk) {
        continue;
      }
      const std::int64_t now = robot_.clock().nowNs();
      if (frame.timestamp_ns > now) {
        future_stamps.fetch_add(1);
      }
      if (frame.image.width != camera.width() || frame.image.height != camera.height()) {
        size_mismatch.fetch_add(1);
      }
      if (!first) {
        if (frame.timestamp_ns <= last_ts || frame.sequence <= last_seq) {
          out_of_order.fetch_add(1);
        }
        const std::int64_t gap = frame.timestamp_ns - last_ts;
        min_gap_ns.store(std::min(min_gap_ns.load(), gap));
        max_gap_ns.store(std::max(max_gap_ns.load(), gap));
      }
      first = false;
      last_ts = frame.timestamp_ns;
      last_seq = frame.sequence;
      bool all_zero = true;
      bool all_same = true;
      const std::uint8_t p0 = frame.image.data[0];
      for (int y = 0; y < frame.image.height; ++y) {
        const std::uint8_t* row = frame.image.row(y);
        for (int x = 0; x < frame.image.width; ++x) {
          all_zero = all_zero && row[x] == 0;
          all_same = all_same && row[x] == p0;
        }
      }
      if (all_zero) {
        blank_frames.fetch_add(1);
        last_blank_ns.store(frame.timestamp_ns);
      }
      if (all_same) {
        flat_frames.fetch_add(1);
      }
      last_timestamp_ns.store(frame.timestamp_ns);
      frames.fetch_add(1);
    }
  }

  LiveRobot& robot_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace divsnav::sim::test
