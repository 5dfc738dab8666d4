#include "divsnav/sim/robot_model.h"

#include <cmath>
#include <numbers>

namespace divsnav::sim {

std::optional<std::string> RobotConfig::validate() const {
  for (double r : {geometry.left_wheel_radius_m, geometry.right_wheel_radius_m}) {
    if (!(r > 0.0 && r < 2.0)) {
      return "robot.wheel_radius_m must be in (0, 2) m";
    }
  }
  if (!(geometry.track_width_m > 0.0 && geometry.track_width_m < 5.0)) {
    return "robot.track_width_m must be in (0, 5) m";
  }
  for (double e : {left_radius_error, right_radius_error, track_width_error}) {
    if (!(std::abs(e) < 0.5)) {
      return "robot radius and track-width errors must be within ±0.5";
    }
  }
  if (!(slip_sigma >= 0.0 && slip_sigma < 0.5)) {
    return "robot.slip_sigma must be in [0, 0.5)";
  }
  if (!(slip_correlation_s > 0.0)) {
    return "robot.slip_correlation_s must be > 0";
  }
  if (encoder_counts_per_rev < 4 || encoder_counts_per_rev > (1 << 24)) {
    return "robot.encoder_counts_per_rev must be in [4, 16777216]";
  }
  if (!(physics_rate_hz >= 50.0 && physics_rate_hz <= 100000.0)) {
    return "robot.physics_rate_hz must be in [50, 100000]";
  }
  return std::nullopt;
}

VirtualRobot::VirtualRobot(const RobotConfig& config, const firmware::FirmwareModelConfig& firmware,
                           SimCanBus* bus)
    : config_(config),
      firmware_(firmware),
      bus_(bus),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / config.physics_rate_hz))),
      rng_(config.seed) {
  firmware_.setEncoderSource(firmware::EncoderSource::kExternal);
}

void VirtualRobot::step(double dt_s) {
  pending_ns_ += static_cast<std::int64_t>(std::llround(dt_s * 1e9));
  while (pending_ns_ >= period_ns_) {
    pending_ns_ -= period_ns_;
    physicsTick();
  }
}

void VirtualRobot::physicsTick() {
  const double dt_s = static_cast<double>(period_ns_) * 1e-9;
  // Host → firmware: every frame written since the last tick acts now.
  hw::CanFrame frame;
  while (bus_->popFromHost(frame)) {
    firmware_.receive(frame);
  }

  // Slip: a Gauss–Markov process per wheel, the relative loss of ground speed.
  if (config_.slip_sigma > 0.0) {
    const double a = std::exp(-dt_s / config_.slip_correlation_s);
    const double b = config_.slip_sigma * std::sqrt(1.0 - a * a);
    slip_left_ = a * slip_left_ + b * normal_(rng_);
    slip_right_ = a * slip_right_ + b * normal_(rng_);
  }

  // The wheels turn as the motors drive them during this tick.
  const firmware::WheelPair wheel = firmware_.wheelVelocity();
  wheel_angle_left_rad_ += wheel.left * dt_s;
  wheel_angle_right_rad_ += wheel.right * dt_s;

  const double r_left = config_.geometry.left_wheel_radius_m * (1.0 + config_.left_radius_error);
  const double r_right = config_.geometry.right_wheel_radius_m * (1.0 + config_.right_radius_error);
  const double track = config_.geometry.track_width_m * (1.0 + config_.track_width_error);
  const double v_left = wheel.left * r_left * (1.0 - std::abs(slip_left_));
  const double v_right = wheel.right * r_right * (1.0 - std::abs(slip_right_));
  const double v = 0.5 * (v_left + v_right);
  const double w = (v_right - v_left) / track;
  const double mid = pose_.theta_rad + 0.5 * w * dt_s;
  pose_.x_m += v * dt_s * std::cos(mid);
  pose_.y_m += v * dt_s * std::sin(mid);
  pose_.theta_rad = std::remainder(pose_.theta_rad + w * dt_s, 2.0 * std::numbers::pi);
  ground_distance_m_ += std::abs(v) * dt_s;

  // The encoders see the wheel rotation, quantised to their resolution.
  const double rad_per_count = 2.0 * std::numbers::pi / config_.encoder_counts_per_rev;
  firmware_.setTrueWheelAngles(
      firmware::WheelPair{std::floor(wheel_angle_left_rad_ / rad_per_count) * rad_per_count,
                          std::floor(wheel_angle_right_rad_ / rad_per_count) * rad_per_count});
  firmware_.step(dt_s);
  time_ns_ += period_ns_;

  // Firmware → host.
  while (firmware_.popTransmit(frame)) {
    bus_->pushToHost(frame);
  }
}

}  // namespace divsnav::sim
