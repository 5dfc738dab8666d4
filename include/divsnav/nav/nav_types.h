#pragma once

#include <cstdint>

namespace divsnav::nav {

/// \brief A planar pose in the odometry frame of a step (teach or replay): x forward at the
/// start of the step, y to the left, θ counter-clockwise. Metres and radians.
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

/// \brief What the wheel encoders say at one instant.
struct OdometrySample {
  std::int64_t timestamp_ns = 0;  ///< CLOCK_MONOTONIC (or simulated) time, nanoseconds
  double distance_m = 0.0;        ///< path length travelled, non-decreasing, metres
  Pose2 pose;                     ///< dead-reckoned pose, odometry frame
};

/// \brief A body velocity command of a differential-drive base.
struct VelocityCommand {
  double linear_mps = 0.0;     ///< forward speed, m/s
  double angular_radps = 0.0;  ///< turn rate, rad/s, positive counter-clockwise (left)
};

/// \brief Wraps an angle to (−π, π].
[[nodiscard]] double wrapAngle(double angle_rad);

/// \brief \a base composed with the relative pose \a delta (delta expressed in base's frame).
[[nodiscard]] Pose2 compose(const Pose2& base, const Pose2& delta);

/// \brief The pose \a pose expressed in the frame of \a base (inverse of compose()).
[[nodiscard]] Pose2 relative(const Pose2& base, const Pose2& pose);

}  // namespace divsnav::nav
