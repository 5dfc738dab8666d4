#pragma once

#include <cstdint>

#include "divsnav/msg/geometry.h"
#include "divsnav/msg/messages.h"

namespace divsnav::nav {

/// \brief Wraps an angle to (−π, π].
[[nodiscard]] double wrapAngle(double angle_rad);

/// \brief \a base composed with the relative pose \a delta (delta expressed in base's frame).
[[nodiscard]] msg::Pose2 compose(const msg::Pose2& base, const msg::Pose2& delta);

/// \brief The pose \a pose expressed in the frame of \a base (inverse of compose()).
[[nodiscard]] msg::Pose2 relative(const msg::Pose2& base, const msg::Pose2& pose);

}  // namespace divsnav::nav
