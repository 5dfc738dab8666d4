#pragma once

#include "divsnav/core/params.h"

namespace divsnav::core {

/// \brief Drift of the robot from the teach path, as estimated from an image shift.
/// Positive values: the robot is (turned, displaced) to the left of the path.
struct DriftEstimate {
  double delta_theta_deg = 0.0;  ///< heading drift Δθ, degrees
  double delta_y_m = 0.0;        ///< sideways drift Δy, metres
};

/// \brief The clipped control law, eqs. 15 and 16: Δθ = clip(g_θ·s, ±limit_θ),
/// Δy = clip(g_y·s, ±limit_y). Real-time safe, pure.
[[nodiscard]] DriftEstimate driftFromShift(int shift_columns, const DivsParams& params);

}  // namespace divsnav::core
