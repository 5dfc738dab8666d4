#pragma once

#include <cstdint>

#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/msg/geometry.h"

namespace divsnav::hw {

/// \brief What the transmitter has sent and failed to send (monotonic counters).
struct MotorControllerTxStats {
  std::uint64_t frames_sent = 0;  ///< frames the bus accepted
  std::uint64_t tx_failures = 0;  ///< commands the bus refused
};

/// \brief The transmitting role of the daemon's side of the divsnav_can.h protocol: encodes
/// wheel velocity set-points, estop, clear-errors, command timeout and limits onto a CanBus.
///
/// Thread safety: owned by one thread (the fixed-rate command loop), which calls everything
/// here; it shares nothing mutable with MotorControllerReceiver, which may read the same bus
/// from another thread when the bus allows that (SocketCanBus does). Real-time safe: no
/// allocation, lock or log; I/O only through bus.write(). Borrows the bus, which must outlive
/// the transmitter.
class MotorControllerTransmitter {
 public:
  MotorControllerTransmitter(CanBus& bus, const MotorControllerConfig& config);
  MotorControllerTransmitter(const MotorControllerTransmitter&) = delete;
  MotorControllerTransmitter& operator=(const MotorControllerTransmitter&) = delete;
  ~MotorControllerTransmitter() = default;
  MotorControllerTransmitter(MotorControllerTransmitter&&) = delete;
  MotorControllerTransmitter& operator=(MotorControllerTransmitter&&) = delete;

  /// \brief SET_WHEEL_VELOCITY, rad/s per wheel (saturated to ±32.767 rad/s). Real-time safe.
  [[nodiscard]] Status sendWheelVelocity(const msg::WheelPair& wheel_speed_radps);
  /// \brief ESTOP (latched in the firmware until sendClearErrors()).
  [[nodiscard]] Status sendEstop();
  [[nodiscard]] Status sendClearErrors();
  /// \brief SET_COMMAND_TIMEOUT, milliseconds (the firmware accepts 10 … 5000).
  [[nodiscard]] Status sendCommandTimeout(std::uint16_t timeout_ms);
  /// \brief SET_LIMITS: per-wheel velocity (rad/s) and acceleration (rad/s²) limits.
  [[nodiscard]] Status sendLimits(double max_velocity_radps, double max_accel_radps2);

  [[nodiscard]] const MotorControllerTxStats& stats() const { return stats_; }

  /// \brief Called with every frame the bus accepted, after the write (the daemon's flight
  /// recorder logs them raw; timestamp_ns is 0: the observer stamps it). Must be real-time
  /// safe. \a observer nullptr: none.
  void observeFrames(MotorControllerReceiver::FrameObserver observer, void* context) {
    observer_ = observer;
    observer_context_ = context;
  }

 private:
  [[nodiscard]] Status send(std::uint32_t command, const std::uint8_t* data, std::uint8_t dlc);

  CanBus& bus_;
  std::uint8_t node_id_;
  MotorControllerTxStats stats_;
  MotorControllerReceiver::FrameObserver observer_ = nullptr;
  void* observer_context_ = nullptr;
};

}  // namespace divsnav::hw
