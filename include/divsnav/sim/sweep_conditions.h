#pragma once

#include <span>
#include <string_view>

#include "divsnav/sim/scenario.h"

namespace divsnav::sim {

/// \brief One named replay condition of `divs-sim sweep --conditions` (issue 13's list) and
/// the targets every case of the grid must meet under it.
struct SweepCondition {
  std::string_view name;            ///< the name on the command line
  std::string_view description;     ///< what it changes, for the summary tables
  double target_lateral_m = 0.0;    ///< |final lateral error| at most this, metres
  double target_heading_deg = 0.0;  ///< |final heading error| at most this, degrees
};

/// \brief The named conditions, in the order the summary lists them: nominal (nothing
/// changed; 0.05 m and 1°), dim (illumination ×0.5, gamma 0.7), bright (×2, gamma 1.4),
/// moving (3 people crossing), removed (20 % of the removable landscape removed or moved),
/// wheel_radius (both wheels 2 % larger than odometry believes), wheel_difference (right
/// wheel 1 % larger than the left), noise (camera noise σ = 4 gray levels); every condition but
/// nominal: 0.10 m and 2°.
[[nodiscard]] std::span<const SweepCondition> sweepConditions();

/// \brief The condition named \a name, or nullptr when there is none.
[[nodiscard]] const SweepCondition* findSweepCondition(std::string_view name);

/// \brief Applies \a condition to the replay of \a scenario (replay conditions and wheels; the
/// teach is left as it is). Applying nominal changes nothing.
void applySweepCondition(const SweepCondition& condition, Scenario& scenario);

}  // namespace divsnav::sim
