#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "divsnav/hardware/can_bus.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/msg/messages.h"

namespace divsnav::hw {

/// \brief Settings of the motor-controller link (both roles).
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

/// \brief The last ENCODER_VELOCITIES report.
struct EncoderVelocities {
  msg::WheelPair wheel_speed_radps;  ///< measured wheel angular velocities, rad/s
  std::uint8_t sample_counter = 0;
  std::int64_t timestamp_ns = 0;  ///< receive time, CLOCK_MONOTONIC (0: never)
};

/// \brief What the receiver has decoded and refused (monotonic counters).
struct MotorControllerRxStats {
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

/// \brief The receiving role of the daemon's side of the divsnav_can.h protocol: decodes
/// heartbeats, encoder reports and other commanders' set-points from a CanBus, counts
/// malformed frames (wrong DLC, unknown ids) and detects silence and bus-off.
///
/// Encoder samples are queued in a ring of kSampleRing samples for the odometry; drain them
/// with popEncoderSample() after every poll() (overflow drops the oldest and is counted).
/// Silence is judged on receive timestamps against the caller's CLOCK_MONOTONIC \a now_ns.
///
/// Another commander: every SET_WHEEL_VELOCITY for our node that the bus delivers counts as
/// one (observedSetpoint(), stats().observed_setpoints; teach records the operator's commands
/// from it). That is sound only on a bus that does not hand a socket its own transmissions:
/// SocketCanBus never does (one CAN_RAW socket for both roles, CAN_RAW_RECV_OWN_MSGS off,
/// see socketcan_bus.h), so the daemon's own set-points are never taken for another
/// commander, while those of any other socket on the host or node on the bus are.
///
/// Thread safety: owned by one thread (the CAN receive thread), which calls everything here;
/// it shares nothing mutable with MotorControllerTransmitter, which may write on the same bus
/// from another thread when the bus allows that (SocketCanBus does). Real-time safe: no
/// allocation, lock or log; I/O only through bus.read(). Borrows the bus, which must outlive
/// the receiver.
class MotorControllerReceiver {
 public:
  static constexpr std::size_t kSampleRing = 32;

  MotorControllerReceiver(CanBus& bus, const MotorControllerConfig& config);
  MotorControllerReceiver(const MotorControllerReceiver&) = delete;
  MotorControllerReceiver& operator=(const MotorControllerReceiver&) = delete;
  ~MotorControllerReceiver() = default;
  MotorControllerReceiver(MotorControllerReceiver&&) = delete;
  MotorControllerReceiver& operator=(MotorControllerReceiver&&) = delete;

  /// \brief Reads and handles frames: waits up to \a timeout_ms for the first, then takes
  /// what is already queued, at most \a max_frames in all. Real-time safe.
  /// \return kOk when at least one frame was handled, else the bus's status (kTimeout, …).
  [[nodiscard]] Status poll(int timeout_ms, int max_frames = 64);

  /// \brief Decodes one frame (what poll() does with each). Never fails: bad frames count.
  void handle(const CanFrame& frame);

  /// \brief Called with every frame poll() reads, before it is decoded (the daemon's flight
  /// recorder logs them raw). Must be real-time safe. \a observer nullptr: none.
  using FrameObserver = void (*)(void* context, const CanFrame& frame);
  void observeFrames(FrameObserver observer, void* context) {
    observer_ = observer;
    observer_context_ = context;
  }

  /// \brief Takes the oldest queued encoder sample. \return false when none is queued.
  [[nodiscard]] bool popEncoderSample(EncoderSample& sample);

  /// \brief Health at \a now_ns (CLOCK_MONOTONIC).
  [[nodiscard]] MotorControllerHealth health(std::int64_t now_ns) const;

  [[nodiscard]] const MotorControllerStatus& status() const { return status_; }
  [[nodiscard]] const EncoderVelocities& velocities() const { return velocities_; }
  /// \brief Last SET_WHEEL_VELOCITY seen from another commander (a joystick while teaching),
  /// stamped with its receive time (0: never).
  [[nodiscard]] const msg::WheelSetpoint& observedSetpoint() const { return observed_setpoint_; }
  /// \brief Receive time of the last encoder sample, ns (0: never).
  [[nodiscard]] std::int64_t lastEncoderNs() const { return last_encoder_ns_; }
  /// \brief Receive time of the bus-off error frame while the bus is off and nothing has been
  /// heard since, ns; 0 when it is not off.
  [[nodiscard]] std::int64_t busOffSinceNs() const { return bus_off_ ? bus_off_ns_ : 0; }
  [[nodiscard]] const MotorControllerRxStats& stats() const { return stats_; }

 private:
  CanBus& bus_;
  MotorControllerConfig config_;
  MotorControllerStatus status_;
  EncoderVelocities velocities_;
  msg::WheelSetpoint observed_setpoint_;
  std::int64_t last_encoder_ns_ = 0;
  std::int64_t bus_off_ns_ = 0;
  bool bus_off_ = false;
  bool have_velocity_counter_ = false;
  std::array<EncoderSample, kSampleRing> samples_{};
  std::size_t sample_head_ = 0;
  std::size_t sample_count_ = 0;
  MotorControllerRxStats stats_;
  FrameObserver observer_ = nullptr;
  void* observer_context_ = nullptr;
};

}  // namespace divsnav::hw
