#pragma once

#include <cstddef>

namespace divsnav::core {

/// \brief Odometry's distance scale along a route, from visual correspondence: how many metres
/// along the taught route one metre of replay odometry covers.
///
/// Each reading pairs the replay's odometry distance since the start (d) with the teach
/// distance of the teach vector the visual search matched (r). With a wheel radius error the
/// gap r − d grows in proportion to d (5 % larger wheels: 5 cm per metre), so the scale is
/// 1 + k with k the least-squares slope through the origin of (d, r − d): Σ d·(r − d) / Σ d²
/// (both start at the route's start). Readings near the start weigh little (d² small); the
/// slope is bounded by ±max_error, and once min_readings readings are in, a reading whose gap
/// lies more than gate_m from the fitted line is rejected (a match that ran ahead, a look-alike
/// stretch).
///
/// Real-time safe (no allocation); O(1) per call. Not thread-safe.
class DistanceScale {
 public:
  struct Params {
    double max_error = 0.15;        ///< bound of |k|, the relative distance error
    double gate_m = 0.25;           ///< rejection gate on a reading's gap from the fit, metres
    std::size_t min_readings = 20;  ///< readings before the gate applies
    double min_distance_m = 0.5;    ///< readings before this odometry distance are ignored
  };

  DistanceScale() = default;
  explicit DistanceScale(const Params& params) : params_(params) {}

  /// \brief Forgets every reading: the scale is 1.
  void reset();
  /// \brief Offers a reading: \a odometry_m since the start, \a route_m along the teach.
  /// \return true when it was used.
  bool offer(double odometry_m, double route_m);
  /// \brief Route metres per odometry metre (1 + k).
  [[nodiscard]] double scale() const { return 1.0 + slope_; }
  /// \brief Readings used since reset().
  [[nodiscard]] std::size_t readings() const { return readings_; }

 private:
  Params params_;
  double sum_dd_ = 0.0;  // Σ d²
  double sum_dg_ = 0.0;  // Σ d·(r − d)
  double slope_ = 0.0;
  std::size_t readings_ = 0;
};

}  // namespace divsnav::core
