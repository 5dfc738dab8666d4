#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "divsnav/hardware/can_bus.h"

namespace divsnav::hw {

/// \brief Settings of the motor-controller client.
struct MotorControllerConfig {
  std::uint8_t node_id = 1;  ///< firmware node id (divsnav_can.h: DIVSNAV_CAN_DEFAULT_NODE_ID)
  /// Silence after which the firmware counts as lost: no HEARTBEAT for this long, ns
  /// (the firmware sends 10 Hz: the default tolerates two lost heartbeats).
  std::int64_t heartbeat_timeout_ns = 300'000'000;
  /// No ENCODER_POSITIONS for this long means the odometry is stale, ns (100 Hz nominal).
  std::int64_t encoder_timeout_ns = 50'000'000;
};

/// \brief One encoder sample: both wheel angles, as the protocol's wrapping counts.
struct EncoderSample {
  std::int32_t left_counts = 0;  ///< 1e-4 rad per count, wraps modulo 2^32
  std::int32_t right_counts = 0;
  std::int64_t timestamp_ns = 0;  ///< receive time, CLOCK_MONOTONIC
};

/// \brief The firmware's last heartbeat.
struct MotorControllerStatus {
  std::uint32_t error_bits = 0;  ///< DIVSNAV_CAN_ERROR_*
  std::uint8_t state = 0;        ///< enum divsnav_can_state
  std::uint8_t alive_counter = 0;
  std::uint16_t command_age_ms = 0;
  std::int64_t timestamp_ns = 0;  ///< receive time, CLOCK_MONOTONIC (0: never heard)
};

/// \brief Wheel velocities of the last ENCODER_VELOCITIES, rad/s.
struct WheelVelocities {
  double left_rad_s = 0.0;
  double right_rad_s = 0.0;
  std::uint8_t sample_counter = 0;
  std::int64_t timestamp_ns = 0;
};

/// \brief What the client has decoded and refused (monotonic counters).
struct MotorControllerStats {
  std::uint64_t heartbeats = 0;
  std::uint64_t encoder_positions = 0;
  std::uint64_t encoder_velocities = 0;
  std::uint64_t observed_setpoints = 0;  ///< SET_WHEEL_VELOCITY from another commander
  std::uint64_t wrong_dlc = 0;           ///< a known message with the wrong length
  std::uint64_t unknown_id = 0;          ///< this node, but a command it never sends; extended
  std::uint64_t other_nodes = 0;         ///< frames of other node ids
  std::uint64_t error_frames = 0;        ///< bus error frames
  std::uint64_t sample_gaps = 0;         ///< encoder samples lost (sample counter jumps)
  std::uint64_t samples_dropped = 0;     ///< samples not drained in time (ring overflow)
  std::uint64_t tx_failures = 0;         ///< commands the bus refused
};

/// \brief Health of the link to the firmware, worst first.
enum class MotorControllerHealth {
  kBusOff,           ///< the CAN controller reported bus-off and nothing was heard since
  kNeverHeard,       ///< no heartbeat yet
  kHeartbeatLost,    ///< heartbeat silent for longer than heartbeat_timeout_ns
  kEncoderLost,      ///< encoder reports silent for longer than encoder_timeout_ns
  kFirmwareStopped,  ///< heard, but in ESTOP or FAULT
  kOk,
};

/// \brief Short lower-case name of \a health for logs ("ok", "heartbeat-lost", …).
[[nodiscard]] const char* toString(MotorControllerHealth health);

/// \brief The daemon's side of the divsnav_can.h protocol on a CanBus: decodes heartbeats,
/// encoder reports and other commanders' set-points, encodes set-points, estop and
/// configuration, counts malformed frames (wrong DLC, unknown ids) and detects silence.
///
/// Encoder samples are queued in a ring of kSampleRing samples for the odometry; drain them
/// with popEncoderSample() after every poll() (overflow drops the oldest and is counted).
/// Silence is judged on receive timestamps against the caller's CLOCK_MONOTONIC \a now_ns.
///
/// Real-time safe (no allocation, lock, log; I/O only through the bus). Not thread-safe: one
/// thread polls and sends. Borrows the bus, which must outlive the client.
class MotorControllerClient {
 public:
  static constexpr std::size_t kSampleRing = 32;

  MotorControllerClient(CanBus& bus, const MotorControllerConfig& config);
  MotorControllerClient(const MotorControllerClient&) = delete;
  MotorControllerClient& operator=(const MotorControllerClient&) = delete;

  /// \brief Reads and handles frames: waits up to \a timeout_ms for the first, then takes
  /// what is already queued, at most \a max_frames in all.
  /// \return kOk when at least one frame was handled, else the bus's status (kTimeout, …).
  [[nodiscard]] Status poll(int timeout_ms, int max_frames = 64);

  /// \brief Decodes one frame (what poll() does with each). Never fails: bad frames count.
  void handle(const CanFrame& frame);

  /// \brief Takes the oldest queued encoder sample. \return false when none is queued.
  [[nodiscard]] bool popEncoderSample(EncoderSample& sample);

  /// \brief SET_WHEEL_VELOCITY, rad/s per wheel (saturated to ±32.767 rad/s).
  [[nodiscard]] Status sendWheelVelocity(double left_rad_s, double right_rad_s);
  /// \brief ESTOP (latched in the firmware until sendClearErrors()).
  [[nodiscard]] Status sendEstop();
  [[nodiscard]] Status sendClearErrors();
  /// \brief SET_COMMAND_TIMEOUT, milliseconds (the firmware accepts 10 … 5000).
  [[nodiscard]] Status sendCommandTimeout(std::uint16_t timeout_ms);
  /// \brief SET_LIMITS: per-wheel velocity (rad/s) and acceleration (rad/s²) limits.
  [[nodiscard]] Status sendLimits(double max_velocity_rad_s, double max_accel_rad_s2);

  /// \brief Health at \a now_ns (CLOCK_MONOTONIC).
  [[nodiscard]] MotorControllerHealth health(std::int64_t now_ns) const;

  [[nodiscard]] const MotorControllerStatus& status() const { return status_; }
  [[nodiscard]] const WheelVelocities& velocities() const { return velocities_; }
  /// \brief Last SET_WHEEL_VELOCITY seen from another commander (a joystick while teaching).
  [[nodiscard]] const WheelVelocities& observedSetpoint() const { return observed_setpoint_; }
  /// \brief Receive time of the last encoder sample, ns (0: never).
  [[nodiscard]] std::int64_t lastEncoderNs() const { return last_encoder_ns_; }
  [[nodiscard]] const MotorControllerStats& stats() const { return stats_; }

 private:
  [[nodiscard]] Status send(std::uint32_t command, const std::uint8_t* data, std::uint8_t dlc);

  CanBus& bus_;
  MotorControllerConfig config_;
  MotorControllerStatus status_;
  WheelVelocities velocities_;
  WheelVelocities observed_setpoint_;
  std::int64_t last_encoder_ns_ = 0;
  std::int64_t bus_off_ns_ = 0;
  bool bus_off_ = false;
  bool have_velocity_counter_ = false;
  std::array<EncoderSample, kSampleRing> samples_{};
  std::size_t sample_head_ = 0;
  std::size_t sample_count_ = 0;
  MotorControllerStats stats_;
};

}  // namespace divsnav::hw
