#pragma once

#include <cstdint>

#include "divsnav/msg/geometry.h"
#include "divsnav/msg/messages.h"

namespace divsnav::nav {

/// \brief A planar pose; in nav, in the odometry frame of a step (teach or replay): x forward
/// at the start of the step.
using Pose2 = msg::Pose2;

/// \brief What the wheel encoders say at one instant.
using OdometrySample = msg::Odometry;

/// \brief A body velocity of a differential-drive base.
using Twist = msg::Twist;
/// \brief A body velocity command of a differential-drive base (the value of a
/// msg::VelocityCommand).
using VelocityCommand = msg::Twist;

/// \brief Wraps an angle to (−π, π].
[[nodiscard]] double wrapAngle(double angle_rad);

/// \brief \a base composed with the relative pose \a delta (delta expressed in base's frame).
[[nodiscard]] Pose2 compose(const Pose2& base, const Pose2& delta);

/// \brief The pose \a pose expressed in the frame of \a base (inverse of compose()).
[[nodiscard]] Pose2 relative(const Pose2& base, const Pose2& pose);

}  // namespace divsnav::nav
