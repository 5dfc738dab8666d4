#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "divsnav/msg/geometry.h"
#include "divsnav/sim/sim_can_bus.h"
#include "divsnav/sim/world_types.h"
#include "firmware_iface/model/firmware_model.h"

namespace divsnav::sim {

/// \brief Physical truth of the virtual Yamabico: how it differs from what the host believes.
///
/// The host's odometry uses the nominal geometry; the physics uses the true one (nominal
/// scaled by the errors below), plus wheel slip, so odometry drifts like a real base.
struct RobotConfig {
  /// Nominal geometry: what the host believes (the scenario's `wheel_radius_m` sets both radii).
  msg::RobotGeometry geometry;
  double left_radius_error = 0.0;   ///< true left radius = nominal · (1 + this)
  double right_radius_error = 0.0;  ///< true right radius = nominal · (1 + this)
  double track_width_error = 0.0;   ///< true track width = nominal · (1 + this)
  /// Wheel slip: standard deviation of the relative ground-speed loss of each wheel (a
  /// Gauss–Markov process with slip_correlation_s), e.g. 0.01 = 1 %.
  double slip_sigma = 0.0;
  double slip_correlation_s = 0.5;  ///< correlation time of the slip process, seconds
  /// Encoder resolution, counts per wheel revolution; the true wheel angle is quantised to it
  /// before the firmware reports it (the CAN protocol's own resolution is finer).
  int encoder_counts_per_rev = 4096;
  double physics_rate_hz = 1000.0;  ///< fixed physics rate, Hz
  std::uint64_t seed = 1;           ///< seed of the slip process

  /// \brief One-line reason when a field is out of range.
  [[nodiscard]] std::optional<std::string> validate() const;
};

/// \brief The virtual Yamabico: differential-drive kinematics at a fixed physics rate, driven
/// by the firmware model (firmware_iface/model) exactly as the real base is driven by its
/// motor controller: the host writes SET_WHEEL_VELOCITY frames on the SimCanBus, the firmware
/// model ramps and lags the wheels, the physics moves the robot with the true (erroneous)
/// wheel radii, track width and slip, and the firmware reports the quantised wheel angles and
/// heartbeats back on the bus.
///
/// Time advances only in step(), in whole physics periods (a remainder is carried), so a run
/// is deterministic for a given config and seed. Not thread-safe; no allocation after
/// construction.
class VirtualRobot {
 public:
  /// \param[in] bus the in-process bus the firmware side of the robot talks on (borrowed).
  VirtualRobot(const RobotConfig& config, const firmware::FirmwareModelConfig& firmware,
               SimCanBus* bus);
  VirtualRobot(const VirtualRobot&) = delete;
  VirtualRobot& operator=(const VirtualRobot&) = delete;

  /// \brief Puts the robot at \a pose (the wheels keep their state).
  void place(const msg::Pose2& pose) { pose_ = pose; }

  /// \brief Advances the simulation by \a dt_s seconds: bus → firmware, physics, firmware →
  /// bus, in physics periods.
  void step(double dt_s);

  /// \brief True pose in the world frame.
  [[nodiscard]] const msg::Pose2& pose() const { return pose_; }
  /// \brief True ground path length travelled (centre of the axle), metres.
  [[nodiscard]] double groundDistance_m() const { return ground_distance_m_; }
  /// \brief Simulation time, nanoseconds since construction.
  [[nodiscard]] std::int64_t timeNs() const { return time_ns_; }
  [[nodiscard]] const firmware::FirmwareModel& firmware() const { return firmware_; }
  [[nodiscard]] const RobotConfig& config() const { return config_; }

 private:
  void physicsTick();

  RobotConfig config_;
  firmware::FirmwareModel firmware_;
  SimCanBus* bus_;
  std::int64_t period_ns_;
  std::int64_t pending_ns_ = 0;
  std::int64_t time_ns_ = 0;
  msg::Pose2 pose_;
  double ground_distance_m_ = 0.0;
  double wheel_angle_left_rad_ = 0.0;
  double wheel_angle_right_rad_ = 0.0;
  double slip_left_ = 0.0;
  double slip_right_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace divsnav::sim
