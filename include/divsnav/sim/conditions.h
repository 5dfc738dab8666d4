#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace divsnav::sim {

/// \brief Scene and sensor conditions of one traversal (teach or replay).
///
/// Everything here is deterministic: the same Conditions (including seed) rendered at the same
/// poses and times gives identical bytes. Values are checked by validate().
struct Conditions {
  /// \brief Global illumination gain applied to the linear image (> 0, 1 = as taught).
  double illumination_gain = 1.0;
  /// \brief Gamma applied before the gain: out = 255 * gain * (in/255)^gamma (> 0).
  double gamma = 1.0;
  /// \brief Azimuth the dominant (sun/window) light comes from, degrees CCW from world +x.
  /// Vertical surfaces get 0.6 + 0.4 max(0, n.l) (n: their normal, l: towards the light);
  /// objects standing on the floor cast a disc shadow offset away from the light, and outdoors
  /// walls and buildings cast their shadow on the ground (sun 45 degrees up: as long as the wall
  /// is high). Shadowed floor keeps 165/256 of its light.
  double light_direction_deg = 0.0;
  /// \brief Gaussian sensor noise, standard deviation in gray levels (>= 0).
  double noise_sigma = 0.0;
  /// \brief Size of occasional auto-exposure jumps as a relative gain (e.g. 0.15 = ±15 %);
  /// 0 disables them. Jumps happen at seeded random times, roughly every 2 s on average.
  double auto_exposure_step = 0.0;
  /// \brief People crossing the route at walking speed (~1.3 m/s), 0..64.
  int moving_objects = 0;
  /// \brief Landscape change: this fraction [0, 1] of the removable objects is removed or moved.
  double removed_objects_fraction = 0.0;
  /// \brief Doors open (leaf swung, room visible behind) instead of closed.
  bool doors_open = false;
  /// \brief Seed of the noise, the exposure jumps, the movers and the removals.
  std::uint64_t seed = 0;

  /// \brief Checks the fields; returns a one-line reason when one is out of range.
  [[nodiscard]] std::optional<std::string> validate() const;
};

}  // namespace divsnav::sim
