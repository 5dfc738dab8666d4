#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "divsnav/core/ground_profile.h"
#include "divsnav/core/param_info.h"

namespace divsnav::nav {

/// \brief How the replay turns drift estimates into motion.
enum class ControlMode {
  kOpenLoop,    ///< no correction: the taught velocity profile only (the benchmark's baseline)
  kPaper,       ///< the paper's manoeuvre to (x + L, y − Δy, θ − Δθ), blind refill after it
  kContinuous,  ///< continuous heading correction on top of the taught profile, no blind phase
};

/// \brief Parameters of teach recording and replay control (beyond the DiVS method itself).
///
/// Each field is declared once here with its unit; forEachNavParam() lists them with names and
/// ranges for configuration files and tools.
struct NavParams {
  ControlMode mode = ControlMode::kPaper;
  /// L of the paper's manoeuvre: forward length of the relative goal pose, metres.
  double maneuver_length_m = 0.3;
  /// Smallest |s| that triggers the paper's manoeuvre, columns (the paper: 1).
  int maneuver_min_shift_columns = 1;
  /// Heading tolerance that ends the manoeuvre's final in-place turn, degrees.
  double maneuver_heading_tolerance_deg = 0.3;
  /// Turn rate of in-place turns and the cap of steering rates, rad/s.
  double max_turn_rate_radps = 0.6;
  /// Estimation pauses while the taught |turn rate| exceeds this, rad/s — or the commanded
  /// one, unless continuous mode stabilises its frames.
  double pause_turn_rate_radps = 0.12;
  /// Continuous mode: heading-loop gain, 1/s (turn rate per radian of heading error).
  double heading_gain_per_s = 2.0;
  /// Continuous mode: cap of the correction turn rate added to the taught one, rad/s.
  /// Without stabilisation it must stay below pause_turn_rate_radps (corrections would pause
  /// estimation otherwise); with stabilisation corrections never pause it.
  double correction_turn_rate_radps = 0.3;
  /// Continuous mode: weight of the lateral drift Δy in the heading target, rad per metre.
  double lateral_heading_gain_rad_per_m = 0.5;
  /// Continuous mode: lookahead of the dead-reckoned lateral correction, metres; 0 = off.
  /// The lateral drift the heading error caused while the stream first filled (blind) is
  /// judged once with the first confident, unclipped heading estimate, then propagated by
  /// odometry against the current target, and steered out over this distance. It recovers
  /// what the paper's Δy recovers by coincidence (g_y / g_θ ≈ the blind distance per degree).
  /// With the drift filter: the distance over which its lateral offset is steered out.
  double lateral_lookahead_m = 3.0;
  /// Continuous mode: low-pass weight of each new estimate in the heading target, 0 … 1.
  double estimate_blend = 0.35;
  /// Estimates with a confidence below this are ignored, 0 … 1 (paper mode: no manoeuvre).
  double min_confidence = 0.05;
  /// The replay raises its low-confidence fault (ReplayController::lowConfidence()) after this
  /// distance of frames fed to the DiVS stream without a usable estimate (valid, and confident
  /// enough to act on), metres; blind refills count, manoeuvres and taught turns do not.
  double low_confidence_distance_m = 1.5;
  /// Continuous mode: estimates below this confidence do not move the heading target, 0 … 1.
  double track_confidence = 0.05;
  /// Continuous mode: after this many low-confidence estimates in a row the lock is taken as
  /// lost: a time zero, so the stream refills and selection restarts from the argmax.
  int reacquire_estimates = 10;
  /// Continuous mode: true = feed the DiVS stream heading-stabilised frames (each frame's
  /// columns remapped by the odometry heading change since the last time zero, as if the camera
  /// had kept its heading; columns turned in from outside the view are black; the default: see
  /// README "Continuous mode"); false = raw frames, the estimate referred to the mean odometry
  /// heading of the frames in the change image (needs correction_turn_rate below
  /// pause_turn_rate).
  bool stabilize = true;
  /// Continuous mode: weight of the floor's look-ahead offset (core::GroundProfile) in the
  /// heading target, 0 … 1; the change vector's shift has the rest. 0 = the floor is not used.
  double ground_weight = 0.5;
  /// Continuous mode: ground estimates below this confidence are not used, 0 … 1.
  double ground_confidence = 0.1;
  /// Continuous mode: the floor steers only while the shift's heading target is within this of
  /// the heading the floor is read in, degrees.
  double ground_gate_deg = 8.0;
  /// Continuous mode: when the believed taught heading moves this far from the one the floor
  /// grid is read in, the ground stream restarts from the new belief, degrees.
  double ground_rebase_deg = 3.0;
  /// Continuous mode: the heading target never leaves the taught heading (by odometry) by
  /// more than this, degrees. 25: a 1 % left/right wheel-radius difference alone turns the
  /// simulated robot's odometry heading ~1.5° per metre away from its true heading (15° over
  /// the sweep's 10 m), which a 15° bound clipped.
  double max_heading_offset_deg = 25.0;
  /// Continuous mode: true = steer on the drift filter's state (core::DriftFilter over heading
  /// error and lateral offset, fed by the shift, the floor and odometry; its Mahalanobis gate
  /// replaces ground_gate and estimate_blend, and the lateral offset is steered out over
  /// lateral_lookahead); false = the gated blend of shift and floor targets above.
  bool drift_filter = true;
  /// Drift filter: how far the image shift moves per metre of lateral offset, rad/m (1/D for
  /// scenery at effective distance D; 0: the shift reads heading only).
  double filter_shift_lateral_rad_per_m = 0.0;
  /// Drift filter: shift readings below this confidence are not offered to it (a weak peak is
  /// as good as a random column), 0 … 1; the lost-lock count still uses track_confidence.
  double filter_shift_confidence = 0.1;
  /// Drift filter: σ of one shift reading at confidence 1 (σ/confidence below it), degrees.
  /// The filter takes each reading with √w times it (w = DivsParams::window_frames): a change
  /// image shares w − 1 of its w frames with the one before, so w readings in a row carry about
  /// one reading's evidence, not w (see DrivingStage).
  double filter_shift_std_deg = 1.0;
  /// Drift filter: σ of one floor reading at confidence 1 (σ/confidence below it), metres;
  /// taken with √w times it, as the shift's.
  double filter_ground_std_m = 0.04;
  /// Drift filter: heading random walk per √metre driven, degrees (odometry heading error:
  /// 0.5 let a 1 % wheel-radius difference's systematic drift lag into a 0.1–0.3 m offset).
  double filter_heading_process_deg = 2.0;
  /// Drift filter: σ of the odometry's heading-drift rate b at the start, degrees per metre
  /// (a 1 % left/right wheel-radius difference on a 0.4 m track turns the robot ≈ 1.4°/m that
  /// odometry does not see: 2 holds it within 1σ. With readings weighed as what they hold, 1
  /// learnt it too slowly: the car park's cases ended 0.05–0.08 m off, one 0.62 m); 0 together
  /// with filter_bias_process: no bias state.
  double filter_bias_std_deg_per_m = 2.0;
  /// Drift filter: b's random walk per √metre driven, degrees per metre.
  double filter_bias_process_deg_per_m = 0.01;
  /// Drift filter: b is learnt only while the taught turn rate is at most this, rad/s (in a
  /// bend an along-track error reads as heading drift); elsewhere it is carried.
  double filter_bias_turn_rate_radps = 0.02;
  /// Drift filter: σ of the start check's heading offset (the route's start view against the
  /// camera's, before the replay moves) as a reading of the heading error ψ at the start,
  /// degrees; 0: the filter starts at ψ = 0 whatever the start check measured. The check reads
  /// an in-place turn to within a column (~1°), with a ±0.25 m offset's parallax within ~6°.
  double filter_start_heading_std_deg = 2.0;
  /// Drift filter: a reading whose innovation exceeds this many standard deviations is
  /// rejected.
  double filter_gate_sigma = 3.0;
  /// Camera mount and floor grid (the camera_hfov also serves the stabilisation's remap).
  core::GroundParams ground;
};

/// \brief Spellings of ControlMode, indexed by the enumerator's value.
inline constexpr std::array<std::string_view, 3> kControlModeNames = {"open_loop", "paper",
                                                                      "continuous"};

/// \brief Calls visit(const core::ParamInfo&, ControlMode&|int&|double&|bool&) for every
/// parameter of \a params, the ground profile's included, in declaration order; the references
/// are const when \a params is. The single list of the navigation parameters.
template <typename Params, typename Visitor>
void forEachNavParam(Params& params, Visitor&& visit) {
  visit(core::ParamInfo::enumeration("mode", kControlModeNames,
                                     "how the replay turns drift estimates into motion"),
        params.mode);
  visit(core::ParamInfo::real("maneuver_length", "m", 0.01, 5.0, "L of the paper's manoeuvre"),
        params.maneuver_length_m);
  visit(core::ParamInfo::integer("maneuver_min_shift", "columns", 1, 100,
                                 "|s| that triggers a manoeuvre"),
        params.maneuver_min_shift_columns);
  visit(core::ParamInfo::real("maneuver_heading_tolerance", "deg", 0.01, 10.0,
                              "heading tolerance ending a manoeuvre"),
        params.maneuver_heading_tolerance_deg);
  visit(core::ParamInfo::real("max_turn_rate", "rad/s", 0.01, 5.0,
                              "in-place turn rate and steering cap"),
        params.max_turn_rate_radps);
  visit(core::ParamInfo::real("pause_turn_rate", "rad/s", 0.001, 5.0,
                              "estimation pauses above this taught or commanded turn rate"),
        params.pause_turn_rate_radps);
  visit(core::ParamInfo::real("heading_gain", "1/s", 0.0, 20.0, "continuous heading-loop gain"),
        params.heading_gain_per_s);
  visit(core::ParamInfo::real("correction_turn_rate", "rad/s", 0.0, 5.0,
                              "continuous correction turn-rate cap"),
        params.correction_turn_rate_radps);
  visit(core::ParamInfo::real("lateral_heading_gain", "rad/m", 0.0, 10.0,
                              "continuous: weight of the lateral drift in the heading target"),
        params.lateral_heading_gain_rad_per_m);
  visit(core::ParamInfo::real(
            "lateral_lookahead", "m", 0.0, 100.0,
            "continuous: lookahead of the dead-reckoned lateral correction (0: off)"),
        params.lateral_lookahead_m);
  visit(core::ParamInfo::real("estimate_blend", "", 0.0, 1.0,
                              "continuous: low-pass weight of estimates"),
        params.estimate_blend);
  visit(core::ParamInfo::real("min_confidence", "", 0.0, 1.0, "estimates below this are ignored"),
        params.min_confidence);
  visit(core::ParamInfo::real("low_confidence_distance", "m", 0.05, 1000.0,
                              "distance without a usable estimate that raises low_confidence"),
        params.low_confidence_distance_m);
  visit(core::ParamInfo::real("track_confidence", "", 0.0, 1.0,
                              "continuous: estimates below this do not steer"),
        params.track_confidence);
  visit(
      core::ParamInfo::integer("reacquire_estimates", "estimates", 1, 100000,
                               "continuous: low-confidence estimates in a row before a time zero"),
      params.reacquire_estimates);
  visit(core::ParamInfo::boolean("stabilize",
                                 "continuous: heading-stabilise frames by odometry before DiVS"),
        params.stabilize);
  visit(core::ParamInfo::real("ground_weight", "", 0.0, 1.0,
                              "continuous: weight of the floor's look-ahead offset (0: off)"),
        params.ground_weight);
  visit(core::ParamInfo::real("ground_confidence", "", 0.0, 1.0,
                              "continuous: ground estimates below this are not used"),
        params.ground_confidence);
  visit(core::ParamInfo::real("ground_gate", "deg", 0.0, 90.0,
                              "continuous: the floor steers while the shift agrees within this"),
        params.ground_gate_deg);
  visit(core::ParamInfo::real("ground_rebase", "deg", 0.0, 90.0,
                              "continuous: the floor grid's heading is re-based beyond this"),
        params.ground_rebase_deg);
  visit(core::ParamInfo::real("max_heading_offset", "deg", 0.1, 90.0,
                              "continuous: bound of the heading target around the taught heading"),
        params.max_heading_offset_deg);
  visit(core::ParamInfo::boolean("drift_filter",
                                 "continuous: steer on the drift filter (false: the gated blend)"),
        params.drift_filter);
  visit(core::ParamInfo::real("filter_shift_lateral", "rad/m", 0.0, 10.0,
                              "drift filter: shift per metre of lateral offset (1/D)"),
        params.filter_shift_lateral_rad_per_m);
  visit(core::ParamInfo::real("filter_shift_confidence", "", 0.0, 1.0,
                              "drift filter: shift readings below this are not used"),
        params.filter_shift_confidence);
  visit(core::ParamInfo::real("filter_shift_std", "deg", 0.01, 30.0,
                              "drift filter: one shift reading's sigma at confidence 1 (w in "
                              "a row weigh as one)"),
        params.filter_shift_std_deg);
  visit(core::ParamInfo::real("filter_ground_std", "m", 0.001, 1.0,
                              "drift filter: one floor reading's sigma at confidence 1 (w in "
                              "a row weigh as one)"),
        params.filter_ground_std_m);
  visit(core::ParamInfo::real("filter_heading_process", "deg", 0.0, 10.0,
                              "drift filter: heading random walk per square-root metre"),
        params.filter_heading_process_deg);
  visit(core::ParamInfo::real("filter_bias_std", "deg/m", 0.0, 20.0,
                              "drift filter: initial sigma of the odometry heading-drift rate"),
        params.filter_bias_std_deg_per_m);
  visit(core::ParamInfo::real("filter_bias_process", "deg/m", 0.0, 5.0,
                              "drift filter: heading-drift rate random walk per square-root metre"),
        params.filter_bias_process_deg_per_m);
  visit(core::ParamInfo::real("filter_bias_turn_rate", "rad/s", 0.0, 10.0,
                              "drift filter: the drift rate is learnt up to this taught turn rate"),
        params.filter_bias_turn_rate_radps);
  visit(core::ParamInfo::real("filter_start_heading", "deg", 0.0, 30.0,
                              "drift filter: sigma of the start check's heading as a reading of "
                              "the heading at the start (0: not used)"),
        params.filter_start_heading_std_deg);
  visit(core::ParamInfo::real("filter_gate", "sigma", 0.5, 100.0,
                              "drift filter: Mahalanobis gate of each reading"),
        params.filter_gate_sigma);
  core::forEachGroundParam(params.ground, visit);
}

/// \brief Checks \a params; std::nullopt when valid, otherwise one sentence saying why not.
[[nodiscard]] std::optional<std::string> validate(const NavParams& params);

[[nodiscard]] std::string_view toString(ControlMode mode);
/// \brief Parses "open_loop", "paper" or "continuous"; false when \a text names none.
[[nodiscard]] bool fromString(std::string_view text, ControlMode& mode);

}  // namespace divsnav::nav
