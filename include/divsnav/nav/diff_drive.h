#pragma once

#include "divsnav/msg/geometry.h"
#include "divsnav/nav/nav_types.h"

namespace divsnav::nav {

/// \brief Inverse kinematics: the wheel angular velocities, rad/s (positive driving forward),
/// that realise \a command on a base of \a geometry (per-wheel radii). Pure, real-time safe.
[[nodiscard]] inline msg::WheelPair toWheelSpeeds(const msg::Twist& command,
                                                  const msg::RobotGeometry& geometry) {
  const double half = 0.5 * geometry.track_width_m * command.angular_radps;
  return msg::WheelPair{(command.linear_mps - half) / geometry.left_wheel_radius_m,
                        (command.linear_mps + half) / geometry.right_wheel_radius_m};
}

/// \brief Forward kinematics: the body velocity of wheel angular velocities
/// \a wheel_speed_radps (rad/s) on a base of \a geometry. Pure, real-time safe.
[[nodiscard]] inline msg::Twist toBodyVelocity(const msg::WheelPair& wheel_speed_radps,
                                               const msg::RobotGeometry& geometry) {
  const double left = wheel_speed_radps.left * geometry.left_wheel_radius_m;
  const double right = wheel_speed_radps.right * geometry.right_wheel_radius_m;
  return msg::Twist{0.5 * (left + right), (right - left) / geometry.track_width_m};
}

}  // namespace divsnav::nav
