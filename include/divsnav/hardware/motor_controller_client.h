#pragma once

#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/hardware/motor_controller_transmitter.h"

namespace divsnav::hw {

/// \brief Both roles of the motor-controller link on one bus, for code where one thread
/// reads and writes (the lockstep simulator, tools, tests): a MotorControllerReceiver and a
/// MotorControllerTransmitter side by side. The daemon, which receives on one thread and
/// transmits from another, holds the two roles separately instead.
///
/// Not thread-safe: one thread calls everything. Real-time safe as its two parts.
struct MotorControllerClient {
  MotorControllerClient(CanBus& bus, const MotorControllerConfig& config)
      : rx(bus, config), tx(bus, config) {}

  MotorControllerReceiver rx;
  MotorControllerTransmitter tx;
};

}  // namespace divsnav::hw
