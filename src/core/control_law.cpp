#include "divsnav/core/control_law.h"

#include <algorithm>

namespace divsnav::core {

DriftEstimate driftFromShift(int shift_columns, const DivsParams& params) {
  const double s = shift_columns;
  DriftEstimate drift;
  drift.delta_theta_deg = std::clamp(params.heading_gain_deg_per_column * s,
                                     -params.heading_limit_deg, params.heading_limit_deg);
  drift.delta_y_m = std::clamp(params.lateral_gain_m_per_column * s, -params.lateral_limit_m,
                               params.lateral_limit_m);
  return drift;
}

}  // namespace divsnav::core
