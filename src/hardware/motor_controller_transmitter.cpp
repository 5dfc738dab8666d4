#include "divsnav/hardware/motor_controller_transmitter.h"

#include <algorithm>

#include "divsnav_can.h"

namespace divsnav::hw {

MotorControllerTransmitter::MotorControllerTransmitter(CanBus& bus,
                                                       const MotorControllerConfig& config)
    : bus_(bus), node_id_(static_cast<std::uint8_t>(config.node_id & DIVSNAV_CAN_NODE_MASK)) {}

Status MotorControllerTransmitter::send(std::uint32_t command, const std::uint8_t* data,
                                        std::uint8_t dlc) {
  CanFrame frame;
  frame.id = divsnav_can_id(node_id_, command);
  frame.dlc = dlc;
  std::copy(data, data + dlc, frame.data.begin());
  const Status s = bus_.write(frame);
  if (s != Status::kOk) {
    ++stats_.tx_failures;
  } else {
    ++stats_.frames_sent;
    if (observer_ != nullptr) {
      observer_(observer_context_, frame);
    }
  }
  return s;
}

Status MotorControllerTransmitter::sendWheelVelocity(const msg::WheelPair& wheel_speed_radps) {
  divsnav_can_set_wheel_velocity m{static_cast<float>(wheel_speed_radps.left),
                                   static_cast<float>(wheel_speed_radps.right)};
  std::uint8_t d[8] = {};
  const std::uint8_t dlc = divsnav_can_pack_set_wheel_velocity(&m, d);
  return send(DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY, d, dlc);
}

Status MotorControllerTransmitter::sendEstop() {
  return send(DIVSNAV_CAN_CMD_ESTOP, nullptr, DIVSNAV_CAN_DLC_ESTOP);
}

Status MotorControllerTransmitter::sendClearErrors() {
  return send(DIVSNAV_CAN_CMD_CLEAR_ERRORS, nullptr, DIVSNAV_CAN_DLC_CLEAR_ERRORS);
}

Status MotorControllerTransmitter::sendCommandTimeout(std::uint16_t timeout_ms) {
  divsnav_can_set_command_timeout m{timeout_ms};
  std::uint8_t d[8] = {};
  const std::uint8_t dlc = divsnav_can_pack_set_command_timeout(&m, d);
  return send(DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT, d, dlc);
}

Status MotorControllerTransmitter::sendLimits(double max_velocity_radps, double max_accel_radps2) {
  divsnav_can_set_limits m{static_cast<float>(max_velocity_radps),
                           static_cast<float>(max_accel_radps2)};
  std::uint8_t d[8] = {};
  const std::uint8_t dlc = divsnav_can_pack_set_limits(&m, d);
  return send(DIVSNAV_CAN_CMD_SET_LIMITS, d, dlc);
}

}  // namespace divsnav::hw
