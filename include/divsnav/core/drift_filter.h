#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace divsnav::core {

/// \brief Noise model and gate of DriftFilter. Standard deviations; "per √m" terms grow the
/// variance linearly with the distance driven.
struct DriftFilterParams {
  double initial_heading_std_rad = 0.2;  ///< ψ at the start (no prior: ~±11°), radians
  double initial_lateral_std_m = 0.3;    ///< y at the start, metres
  /// Heading random walk per √metre driven (odometry heading error, wheel differences), rad.
  double heading_process_std_rad = 0.01;
  /// Lateral random walk per √metre driven (slip, distance error), metres.
  double lateral_process_std_m = 0.005;
  /// b at the start: the odometry's heading-drift rate (unequal wheels turn the robot this
  /// much per metre without odometry seeing it), rad/m. 0 together with bias_process_std:
  /// no bias state (the filter over ψ and y alone, bit for bit).
  double initial_bias_std_rad_per_m = 0.0;
  /// b's random walk per √metre driven, rad/m (b is slow: a wheel's radius, a tyre's wear).
  double bias_process_std_rad_per_m = 0.0;
  /// σ of a shift measurement at confidence 1, radians; σ = this / confidence.
  double shift_std_rad = 0.02;
  /// How far a shift reading moves per metre of lateral offset, rad/m: 1/D for scenery at
  /// effective distance D (0: the shift sees heading only).
  double shift_lateral_rad_per_m = 0.3;
  /// σ of a floor measurement at confidence 1, metres; σ = this / confidence.
  double ground_std_m = 0.04;
  /// Confidences are floored at this before they scale a variance (0 < floor ≤ 1).
  double min_confidence = 0.02;
  /// Mahalanobis gate: a measurement whose innovation exceeds this many of its standard
  /// deviations is rejected.
  double gate_sigma = 3.0;
  /// After this many rejected measurements in a row (of any kind, none accepted between), the
  /// state is taken to be lost: its covariance is reset to the initial one (≥ 1).
  int reset_after_rejections = 6;
};

/// \brief Checks \a params; std::nullopt when valid, otherwise one sentence saying why not.
[[nodiscard]] std::optional<std::string> validate(const DriftFilterParams& params);

/// \brief What became of one measurement offered to the filter.
enum class FilterVerdict : std::uint8_t {
  kNone,      ///< none offered
  kAccepted,  ///< within the gate: the state was updated
  kRejected,  ///< outside the gate: ignored as an outlier
};

/// \brief A Kalman filter over the replay's drift from the taught path: heading error ψ
/// (robot heading − taught heading, + = turned left, radians), lateral offset y (+ = left
/// of the path, metres) and the odometry's heading-drift rate b (rad/m: how far the robot
/// turns left per metre driven that odometry does not see, as unequal wheel radii make it).
///
/// Models (small angles are not assumed in the prediction):
/// - prediction by odometry: after ds metres with the odometry heading (relative to the
///   taught one) changed by Δo, ψ ← ψ + Δo + b·ds, y ← y + ds·sin(ψ_mid) (ψ_mid: mean of ψ
///   before and after) and b ← b; the variances grow by heading_process_std² · ds,
///   lateral_process_std² · ds and bias_process_std² · ds. b is learnt where the readings
///   observe ψ (its trend against odometry's) and carried where none come (a blind bend);
/// - the image shift: z = ψ + a − b·l + k·y (radians), with a the reference heading of the
///   reading relative to the current heading (odometry, radians), l the distance driven since
///   the frames it was read in (their heading then was ψ − b·l by the odometry's a) and
///   k = shift_lateral_rad_per_m;
/// - the floor: z = y + X_g·(ψ + a − b·l) (metres), the look-ahead lateral offset X_g ahead,
///   read in a reference heading a from the current one, l as above.
/// Each measurement's σ is its σ at confidence 1 over its confidence (a peak margin: 0.1 is
/// a weak peak, ten times less sure than a clear one). A measurement
/// whose squared innovation exceeds gate_sigma² times its innovation variance is rejected, so
/// a confident but wrong shift is outvoted by the floor and the reverse; after
/// reset_after_rejections rejections in a row the covariance is reset to the initial one (a
/// state that no measurement agrees with is not kept confidently).
///
/// Plain 3×3 arithmetic: no allocation, no I/O, deterministic; every method is real-time safe
/// and O(1). Not thread-safe.
class DriftFilter {
 public:
  DriftFilter() { reset(DriftFilterParams{}); }

  /// \brief Starts again at ψ = y = 0 with the initial covariance of \a params (validated by
  /// the caller: see validate()).
  void reset(const DriftFilterParams& params);
  /// \brief Starts again with the current parameters.
  void reset() { reset(params_); }

  /// \brief Whether the readings that follow may move b (true after reset()). Off, an update
  /// is a consider (Schmidt) update: ψ and y take the reading with b's uncertainty accounted
  /// for, b and its variance stay — where the readings' model of the drift is poor (a bend:
  /// its along-track error reads as heading) the rate learnt before is carried unchanged.
  void setBiasLearning(bool learn) { learn_bias_ = learn; }
  [[nodiscard]] bool biasLearning() const { return learn_bias_; }

  /// \brief Odometry prediction over \a distance_m (≥ 0; negative is taken as 0) with the
  /// heading relative to the taught one changed by \a heading_change_rad.
  void predict(double distance_m, double heading_change_rad);

  /// \brief A direct reading of ψ, \a heading_rad with standard deviation \a std_rad (> 0;
  /// otherwise nothing is offered and kNone returned): the start check's heading offset, read
  /// from the route's start view before the replay moves.
  FilterVerdict updateHeading(double heading_rad, double std_rad);

  /// \brief The image shift read as a heading \a shift_rad (+ = the robot turned left) in a
  /// reference heading \a reference_rad from the current one, with \a confidence (0 … 1),
  /// from frames \a lever_m metres back (≥ 0; see the class: the drift b·l since them).
  FilterVerdict updateShift(double shift_rad, double reference_rad, double confidence,
                            double lever_m = 0.0);

  /// \brief The floor's look-ahead lateral offset \a lateral_m (+ = left) \a lookahead_m
  /// ahead (> 0), read in a reference heading \a reference_rad from the current one, with
  /// \a confidence (0 … 1), from frames \a lever_m metres back (≥ 0).
  FilterVerdict updateGround(double lateral_m, double lookahead_m, double reference_rad,
                             double confidence, double lever_m = 0.0);

  /// \brief ψ: heading error, radians, + = turned left of the taught heading.
  [[nodiscard]] double heading_rad() const { return x_[0]; }
  /// \brief y: lateral offset, metres, + = left of the path.
  [[nodiscard]] double lateral_m() const { return x_[1]; }
  /// \brief b: the odometry's heading-drift rate, rad/m, + = the robot turns left unseen.
  [[nodiscard]] double bias_rad_per_m() const { return x_[2]; }
  [[nodiscard]] double headingStd_rad() const;
  [[nodiscard]] double lateralStd_m() const;
  [[nodiscard]] double biasStd_rad_per_m() const;
  /// \brief Covariance of ψ and y, rad·m.
  [[nodiscard]] double covariance() const { return p_[kPsiY]; }
  /// \brief Covariance of ψ and b, rad²/m.
  [[nodiscard]] double headingBiasCovariance() const { return p_[kPsiB]; }
  /// \brief The last measurement's squared Mahalanobis distance (innovation² / variance).
  [[nodiscard]] double lastMahalanobis2() const { return last_mahalanobis2_; }
  /// \brief Measurements accepted and rejected since reset().
  [[nodiscard]] std::uint32_t accepted() const { return accepted_; }
  [[nodiscard]] std::uint32_t rejected() const { return rejected_; }
  /// \brief Covariance resets (reset_after_rejections) since reset().
  [[nodiscard]] std::uint32_t covarianceResets() const { return covariance_resets_; }
  [[nodiscard]] const DriftFilterParams& params() const { return params_; }

 private:
  // The upper triangle of the symmetric P, row by row.
  static constexpr int kPsiPsi = 0;
  static constexpr int kPsiY = 1;
  static constexpr int kPsiB = 2;
  static constexpr int kYY = 3;
  static constexpr int kYB = 4;
  static constexpr int kBB = 5;

  // One scalar measurement z = h·x + offset with variance r.
  FilterVerdict update(const double (&h)[3], double offset, double z, double r);

  DriftFilterParams params_;
  double x_[3] = {0.0, 0.0, 0.0};                 // ψ, y, b
  double p_[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};  // P: ψψ, ψy, ψb, yy, yb, bb
  double last_mahalanobis2_ = 0.0;
  std::uint32_t accepted_ = 0;
  std::uint32_t rejected_ = 0;
  std::uint32_t covariance_resets_ = 0;
  int rejected_run_ = 0;
  bool learn_bias_ = true;
};

}  // namespace divsnav::core
