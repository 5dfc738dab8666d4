#pragma once

namespace divsnav::msg {

/// \brief A planar pose: x forward, y to the left, θ counter-clockwise. Metres and radians.
///
/// The one pose type of the tree. Its frame is stated where it is used: the world frame of
/// the simulator, or the odometry frame of a step (teach or replay) with x forward at its start.
struct Pose2 {
  double x_m = 0.0;        ///< metres
  double y_m = 0.0;        ///< metres
  double theta_rad = 0.0;  ///< radians, counter-clockwise
};

/// \brief A body velocity of a differential-drive base.
struct Twist {
  double linear_mps = 0.0;     ///< forward speed, m/s
  double angular_radps = 0.0;  ///< turn rate, rad/s, positive counter-clockwise (left)
};

/// \brief One value per wheel. The unit is stated by the name of the variable or field that
/// holds it (`wheel_speed_radps`, `wheel_angle_rad`).
struct WheelPair {
  double left = 0.0;
  double right = 0.0;
};

/// \brief Geometry of a differential-drive base as the host believes it (the firmware only
/// knows wheel rotation): calibrated per-wheel radii and the track.
struct RobotGeometry {
  double left_wheel_radius_m = 0.1;   ///< left wheel radius, metres (> 0)
  double right_wheel_radius_m = 0.1;  ///< right wheel radius, metres (> 0)
  double track_width_m = 0.4;         ///< distance between the wheel contact points, metres (> 0)
};

}  // namespace divsnav::msg
