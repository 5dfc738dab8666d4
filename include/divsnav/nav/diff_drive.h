#pragma once

#include "divsnav/nav/nav_types.h"

namespace divsnav::nav {

/// \brief Nominal geometry of a differential-drive base: what the host believes (the
/// firmware only knows wheel rotation).
struct DiffDriveGeometry {
  double wheel_radius_m = 0.1;  ///< nominal wheel radius, metres (> 0)
  double track_width_m = 0.4;   ///< nominal distance between the wheel contact points, metres
};

/// \brief Wheel angular velocities, rad/s, positive driving forward.
struct WheelSpeeds {
  double left_radps = 0.0;
  double right_radps = 0.0;
};

/// \brief Inverse kinematics: the wheel speeds that realise \a command. Pure, real-time safe.
[[nodiscard]] inline WheelSpeeds toWheelSpeeds(const VelocityCommand& command,
                                               const DiffDriveGeometry& geometry) {
  const double half = 0.5 * geometry.track_width_m * command.angular_radps;
  return WheelSpeeds{(command.linear_mps - half) / geometry.wheel_radius_m,
                     (command.linear_mps + half) / geometry.wheel_radius_m};
}

/// \brief Forward kinematics: the body velocity of wheel speeds \a wheels. Pure.
[[nodiscard]] inline VelocityCommand toBodyVelocity(const WheelSpeeds& wheels,
                                                    const DiffDriveGeometry& geometry) {
  const double left = wheels.left_radps * geometry.wheel_radius_m;
  const double right = wheels.right_radps * geometry.wheel_radius_m;
  return VelocityCommand{0.5 * (left + right), (right - left) / geometry.track_width_m};
}

}  // namespace divsnav::nav
