#pragma once

#include <cstdint>

#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/motor_controller_transmitter.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/msg/messages.h"

namespace divsnav::hw {

/// \brief The transmitting half of the host's link to the drive base: a body velocity
/// command → wheel speeds (nav::toWheelSpeeds with the nominal geometry) → SET_WHEEL_VELOCITY
/// on a CanBus.
///
/// Thread safety: owned by one thread (the fixed-rate command loop). It shares nothing
/// mutable with OdometryReceiver, which may receive on the same bus from the CAN receive
/// thread. Real-time safe: no allocation, lock or log; I/O only through bus.write().
class WheelCommandSender {
 public:
  /// \brief Borrows \a bus (must outlive this); no I/O.
  WheelCommandSender(CanBus& bus, const MotorControllerConfig& link,
                     const msg::RobotGeometry& geometry);
  WheelCommandSender(const WheelCommandSender&) = delete;
  WheelCommandSender& operator=(const WheelCommandSender&) = delete;
  ~WheelCommandSender() = default;
  WheelCommandSender(WheelCommandSender&&) = delete;
  WheelCommandSender& operator=(WheelCommandSender&&) = delete;

  /// \brief Sends the wheel set-point that realises \a command; \a now_ns (CLOCK_MONOTONIC or
  /// simulated time) stamps it. Real-time safe.
  /// \return the bus's status (kOk: handed to the bus).
  [[nodiscard]] Status send(const msg::VelocityCommand& command, std::int64_t now_ns);

  /// \brief The last set-point send() made (whether or not the bus took it).
  [[nodiscard]] const msg::WheelSetpoint& lastSetpoint() const { return last_; }
  /// \brief The protocol transmitter, for estop, clear-errors, command timeout and limits.
  [[nodiscard]] MotorControllerTransmitter& transmitter() { return transmitter_; }
  [[nodiscard]] const msg::RobotGeometry& geometry() const { return geometry_; }

 private:
  MotorControllerTransmitter transmitter_;
  msg::RobotGeometry geometry_;
  msg::WheelSetpoint last_;
};

}  // namespace divsnav::hw
