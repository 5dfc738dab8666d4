#include "divsnav/sim/conditions.h"

#include <cmath>

namespace divsnav::sim {

std::optional<std::string> Conditions::validate() const {
  if (!(illumination_gain > 0.0 && illumination_gain <= 100.0)) {
    return "illumination_gain must be in (0, 100], got " + std::to_string(illumination_gain);
  }
  if (!(gamma > 0.0 && gamma <= 10.0)) {
    return "gamma must be in (0, 10], got " + std::to_string(gamma);
  }
  if (!std::isfinite(light_direction_deg)) {
    return "light_direction_deg must be finite";
  }
  if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0)) {
    return "noise_sigma must be in [0, 100] gray levels, got " + std::to_string(noise_sigma);
  }
  if (!(auto_exposure_step >= 0.0 && auto_exposure_step < 1.0)) {
    return "auto_exposure_step must be in [0, 1), got " + std::to_string(auto_exposure_step);
  }
  if (moving_objects < 0 || moving_objects > 64) {
    return "moving_objects must be in [0, 64], got " + std::to_string(moving_objects);
  }
  if (!(removed_objects_fraction >= 0.0 && removed_objects_fraction <= 1.0)) {
    return "removed_objects_fraction must be in [0, 1], got " +
           std::to_string(removed_objects_fraction);
  }
  return std::nullopt;
}

}  // namespace divsnav::sim
