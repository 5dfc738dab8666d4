#include "divsnav/hardware/wheel_command_sender.h"

#include "divsnav/nav/diff_drive.h"

namespace divsnav::hw {

WheelCommandSender::WheelCommandSender(CanBus& bus, const MotorControllerConfig& link,
                                       const msg::RobotGeometry& geometry)
    : transmitter_(bus, link), geometry_(geometry) {}

Status WheelCommandSender::send(const msg::VelocityCommand& command, std::int64_t now_ns) {
  last_.timestamp_ns = now_ns;
  last_.wheel_speed_radps = nav::toWheelSpeeds(command.twist, geometry_);
  return transmitter_.sendWheelVelocity(last_.wheel_speed_radps);
}

}  // namespace divsnav::hw
