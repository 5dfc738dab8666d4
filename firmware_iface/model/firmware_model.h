#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "divsnav/hardware/can_bus.h"
#include "divsnav/msg/geometry.h"
#include "divsnav_can.h"

namespace divsnav::firmware {

/// \brief The tree's one wheel-pair type (units given by the name that holds it).
using WheelPair = msg::WheelPair;

/// \brief Parameters of the modelled motor controller. Units in the names; the defaults are
/// what the robot's firmware ships with.
struct FirmwareModelConfig {
  std::uint8_t node_id = DIVSNAV_CAN_DEFAULT_NODE_ID;  ///< 0 … 63
  double tick_s = 0.001;                               ///< control period of the firmware, > 0
  double speed_loop_time_constant_s = 0.05;            ///< first-order wheel response (0: ideal)
  double max_velocity_rad_s = 20.0;                    ///< set-points are clamped to ± this
  double max_accel_rad_s2 = 20.0;                      ///< ramp of the velocity reference
  double estop_decel_rad_s2 = 100.0;                   ///< ramp to zero after ESTOP
  double command_timeout_s = 0.2;                      ///< deadman; changed by SET_COMMAND_TIMEOUT
  double heartbeat_period_s = 0.1;                     ///< HEARTBEAT period
  double encoder_period_s = 0.01;                      ///< ENCODER_POSITIONS/VELOCITIES period
};

/// \brief Where the encoders' wheel angle comes from.
enum class EncoderSource {
  kModel,     ///< the wheels turn exactly as the speed loop says (default)
  kExternal,  ///< the simulator feeds the true wheel angles with setTrueWheelAngles()
};

/// \brief Counters of what the model received and could not send.
struct FirmwareModelStats {
  std::uint64_t frames_received = 0;  ///< frames addressed to this node
  std::uint64_t frames_ignored = 0;   ///< other nodes, extended, error frames
  std::uint64_t bad_dlc = 0;          ///< known command with a wrong DLC (BAD_FRAME)
  std::uint64_t unknown_command = 0;  ///< command id this node does not accept
  std::uint64_t setpoints = 0;        ///< valid SET_WHEEL_VELOCITY frames
  std::uint64_t config_rejected = 0;  ///< SET_* with an out-of-range value
  std::uint64_t tx_dropped = 0;       ///< frames lost because the transmit queue was full
};

/// \brief A deterministic, host-built model of the motor-controller firmware speaking the
/// divsnav_can.h protocol: what the simulator and the tests put on the other end of the bus.
///
/// Per wheel, the velocity reference ramps towards the set-point at max_accel_rad_s2 (at
/// estop_decel_rad_s2 towards zero after ESTOP) and the wheel follows the reference as a
/// first-order lag of speed_loop_time_constant_s, so |d velocity/dt| never exceeds the ramp.
/// Every valid SET_WHEEL_VELOCITY re-arms the command-timeout deadman; when it expires the
/// reference ramps to zero, COMMAND_TIMEOUT is set and the state becomes IDLE until the next
/// set-point (the deadman does not latch; ESTOP does).
///
/// The BOOT heartbeat goes out at the first tick, the following ones at every multiple of
/// heartbeat_period_s; encoder reports at every multiple of encoder_period_s.
///
/// State (reported in HEARTBEAT): BOOT (first heartbeat after construction or reboot()) →
/// IDLE ⇄ RUNNING (fresh set-points); any → ESTOP on ESTOP, ESTOP → IDLE on CLEAR_ERRORS; any →
/// FAULT while the encoder fault is injected (wheels ramp to zero).
///
/// Time only advances in step(), in whole ticks of tick_s (a remainder is carried to the next
/// call), so a run is reproducible bit for bit. Frames given to receive() act at the current
/// model time. Transmitted frames (timestamped with model time) wait in a fixed queue of
/// kTxQueueCapacity frames until popTransmit(); drain it after every step().
///
/// No threads, no I/O, no allocation. Not thread-safe: one caller drives it.
class FirmwareModel {
 public:
  static constexpr std::size_t kTxQueueCapacity = 64;

  /// \param[in] config parameters; values out of range are clamped to sane minimums.
  explicit FirmwareModel(const FirmwareModelConfig& config = {});
  FirmwareModel(const FirmwareModel&) = delete;
  FirmwareModel& operator=(const FirmwareModel&) = delete;

  /// \brief Processes one frame from the bus (ignored unless addressed to this node).
  void receive(const hw::CanFrame& frame);

  /// \brief Advances model time by \a dt_s seconds (≥ 0), running every whole tick inside.
  void step(double dt_s);

  /// \brief Takes the oldest frame the firmware transmitted.
  /// \return false when nothing is waiting.
  [[nodiscard]] bool popTransmit(hw::CanFrame& frame);

  /// \brief Chooses where the encoder angles come from (default kModel).
  void setEncoderSource(EncoderSource source);

  /// \brief With kExternal: the true wheel angles, rad, at the end of the next step(); the
  /// encoders move linearly from the previous value across the ticks of that step.
  void setTrueWheelAngles(const WheelPair& angles_rad);

  /// \brief Injects (or removes) an encoder fault: no encoder frames, FAULT, wheels stop.
  void setEncoderFault(bool fault);

  /// \brief A power cycle: wheels stopped, set-point and errors cleared, encoder counts
  /// restart at 0, next heartbeat says BOOT. Model time keeps running.
  void reboot();

  /// \brief Wheel angular velocity the motors produce, rad/s: what the simulator applies to
  /// the wheels (before its slip and radius errors).
  [[nodiscard]] WheelPair wheelVelocity() const { return velocity_rad_s_; }
  /// \brief Wheel angle the encoders measure, rad, since construction or reboot().
  [[nodiscard]] WheelPair wheelAngle() const { return angle_rad_; }
  /// \brief Velocity reference after the acceleration ramp, rad/s.
  [[nodiscard]] WheelPair reference() const { return reference_rad_s_; }
  /// \brief Last accepted set-point (after clamping), rad/s.
  [[nodiscard]] WheelPair setpoint() const { return setpoint_rad_s_; }
  /// \brief enum divsnav_can_state as the next heartbeat reports it.
  [[nodiscard]] std::uint8_t state() const;
  /// \brief DIVSNAV_CAN_ERROR_* bits currently set.
  [[nodiscard]] std::uint32_t errorBits() const { return error_bits_; }
  /// \brief Current deadman timeout, seconds.
  [[nodiscard]] double commandTimeout() const { return command_timeout_s_; }
  /// \brief Model time, nanoseconds since construction.
  [[nodiscard]] std::int64_t timeNs() const { return time_ns_; }
  [[nodiscard]] const FirmwareModelStats& stats() const { return stats_; }
  [[nodiscard]] const FirmwareModelConfig& config() const { return config_; }

 private:
  void tick();
  void transmit(std::uint32_t command, const std::uint8_t* data, std::uint8_t dlc);
  void sendHeartbeat();
  void sendEncoders();
  [[nodiscard]] bool setpointFresh() const;

  FirmwareModelConfig config_;
  std::int64_t tick_ns_;
  std::int64_t pending_ns_ = 0;
  std::int64_t time_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
  std::int64_t next_encoder_ns_ = 0;
  std::int64_t last_setpoint_ns_ = 0;
  bool have_setpoint_ = false;
  bool booting_ = true;
  bool estop_ = false;
  bool encoder_fault_ = false;
  double command_timeout_s_;
  double max_velocity_rad_s_;
  double max_accel_rad_s2_;
  std::uint32_t error_bits_ = 0;
  std::uint8_t alive_counter_ = 0;
  std::uint8_t sample_counter_ = 0;
  WheelPair setpoint_rad_s_;
  WheelPair reference_rad_s_;
  WheelPair velocity_rad_s_;
  WheelPair angle_rad_;
  WheelPair angle_at_last_sample_rad_;
  EncoderSource encoder_source_ = EncoderSource::kModel;
  WheelPair external_from_rad_;
  WheelPair external_to_rad_;
  WheelPair encoder_zero_rad_;
  std::int64_t external_step_ticks_ = 0;
  std::int64_t external_tick_ = 0;
  std::array<hw::CanFrame, kTxQueueCapacity> tx_{};
  std::size_t tx_head_ = 0;
  std::size_t tx_size_ = 0;
  FirmwareModelStats stats_;
};

}  // namespace divsnav::firmware
