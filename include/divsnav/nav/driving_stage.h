#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "divsnav/core/distance_scale.h"
#include "divsnav/core/drift_filter.h"
#include "divsnav/core/params.h"
#include "divsnav/msg/messages.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/route.h"

namespace divsnav::nav {

/// \brief The clock of time correspondence in \a feedback read at \a timestamp_ns (not before
/// the command that set it): time along the taught profile, seconds.
[[nodiscard]] double profileTimeAt_s(const msg::DrivingFeedback& feedback,
                                     std::int64_t timestamp_ns);

/// \brief Distance along the taught route, metres, for \a odometry_m metres of odometry since
/// the replay start, as \a feedback maps them: × distance_scale (exactly \a odometry_m
/// without visual correspondence).
[[nodiscard]] inline double routeDistance_m(const msg::DrivingFeedback& feedback,
                                            double odometry_m) {
  return odometry_m * feedback.distance_scale;
}

/// \brief Phase of the driving stage.
enum class DrivingState : std::uint8_t {
  kIdle,      ///< no replay: the command is zero
  kDriving,   ///< the taught profile, with continuous steering in continuous mode
  kManeuver,  ///< paper mode: driving to the manoeuvre's goal pose
  kFinished,  ///< the taught distance has been driven: the command is zero
};

/// \brief The replay's driving stage: drift estimates and odometry in, velocity commands out.
///
/// Motion follows the taught velocity profile indexed by travelled distance (at least 5 cm/s
/// until the end). Control modes (NavParams::mode):
/// - open loop: the profile alone (the baseline);
/// - paper: an estimate with |s| ≥ NavParams::maneuver_min_shift_columns and a confidence of
///   at least NavParams::min_confidence starts the manoeuvre to the relative goal pose
///   (x + L, y − Δy, θ − Δθ) from the frame's pose — towards the goal point, then an in-place
///   turn to the goal heading; at the goal a new time zero is asked of the estimation stage;
/// - continuous: each estimate at least NavParams::track_confidence sets a heading target
///   reference − Δθ − k_y·Δy, blended (NavParams::estimate_blend) into a running target
///   relative to the taught heading and bounded by NavParams::max_heading_offset_deg; with the
///   floor steering, the target blends in reference − atan(L / X_g) with NavParams::ground_weight
///   while the floor's confidence reaches NavParams::ground_confidence and the shift's target
///   lies within NavParams::ground_gate_deg of the floor's reference; otherwise, with
///   NavParams::lateral_lookahead_m > 0, the dead-reckoned lateral drift is steered out over the
///   lookahead. A capped proportional heading loop adds its turn rate to the taught one.
///   NavParams::reacquire_estimates unusable estimates in a row (low confidence or flat) are a
///   lost lock: a time zero is asked.
///   With NavParams::drift_filter (the default) all of that steering is replaced by
///   core::DriftFilter over (heading error ψ, lateral offset y, odometry heading-drift rate b):
///   odometry predicts it at every command, each estimate offers it the shift as the heading
///   its columns span, s·hfov/d (core::columnAngle_rad(); at least filter_shift_confidence and
///   track_confidence, and within the law's range: |g_θ·s| ≤ heading_limit, beyond which it is
///   typically parallax) and the floor's L (at least ground_confidence), each read in its
///   reference heading and gated by its innovation, each with √w times the σ of one reading
///   (filter_shift_std, filter_ground_std; w = DivsParams::window_frames, as successive change
///   images share w − 1 frames: w readings in a row weigh as one); the heading loop aims at
///   −atan(y / lateral_lookahead) − ψ relative to the current heading (bounded like the target
///   above), minus the turn b·v that the drift adds unseen, and the heading offset target it
///   publishes (the floor grid's reference) is the believed taught heading, θ_odom − ψ.
///   Its state and verdicts are DrivingFeedback::filter.
/// With visual correspondence (paper and continuous mode), each estimate at least
/// track_confidence offers its matched teach vector's distance to core::DistanceScale, and
/// the profile, the route's end and DrivingFeedback::distance_scale go by the distance along
/// the route it gives (odometry distance × scale): a replay whose wheels are larger than the
/// nominal ones stops where the teach ended, not 5 % beyond it. Only on a route whose taught
/// turn rate never exceeds pause_turn_rate (no bend the estimation pauses in: there the
/// matches jump and the scale, fed back into the visual search, ran away). Other
/// correspondences drive by odometry distance alone (the scale stays exactly 1).
/// The estimation stage learns what it needs only from feedback() (msg::DrivingFeedback): the
/// time-zero epoch, whether frames are discarded, the heading target, the correction turn
/// rate and the profile clock of time correspondence (commanded progress along the profile:
/// out.linear / taught speed, clamped to [0, 1]).
///
/// State machine: idle →start()→ driving →(paper: estimate beyond the threshold)→ manoeuvre
/// →(goal reached)→ driving; any →(taught length driven)→ finished; stop() → idle.
///
/// configure() may allocate; everything else is real-time safe (no allocation, no I/O, no
/// lock), O(1) per call amortised. Not thread-safe: one thread calls all methods.
class DrivingStage {
 public:
  DrivingStage() = default;
  DrivingStage(const DrivingStage&) = delete;
  DrivingStage& operator=(const DrivingStage&) = delete;
  DrivingStage(DrivingStage&&) = delete;
  DrivingStage& operator=(DrivingStage&&) = delete;
  ~DrivingStage() = default;

  /// \brief Takes the parameters. \return std::nullopt or why they are invalid.
  [[nodiscard]] std::optional<std::string> configure(const core::DivsParams& divs,
                                                     const NavParams& nav);
  /// \brief Begins driving \a route (borrowed, not empty) from \a origin. \a ground_steers:
  /// the estimation stage's EstimationStage::groundSteers() for the same start.
  /// \a start_heading_rad: the robot's heading relative to the route's start heading as the
  /// start check measured it (+ = turned left; nav::StartMatch::heading_offset_deg), or none.
  /// When the drift filter steers and control.filter_start_heading is positive, the filter
  /// takes it as a reading of ψ with that standard deviation; otherwise it is ignored.
  void start(const Route* route, const msg::Odometry& origin, bool ground_steers,
             std::optional<double> start_heading_rad = std::nullopt);
  /// \brief Ends the replay: the command is zero until the next start().
  void stop();

  /// \brief Acts on one estimation-stage output (only kPushed frames change anything).
  /// \return the feedback after it.
  const msg::DrivingFeedback& step(const msg::DriftEstimate& estimate, std::int64_t now_ns);
  /// \brief The velocity command for the latest \a odometry at \a now_ns.
  [[nodiscard]] msg::VelocityCommand step(const msg::Odometry& odometry, std::int64_t now_ns);

  /// \brief What the estimation stage needs of this stage (see the class description).
  [[nodiscard]] const msg::DrivingFeedback& feedback() const { return feedback_; }
  [[nodiscard]] DrivingState state() const { return state_; }
  /// \brief Continuous mode's drift filter (its state is meaningful when it steers).
  [[nodiscard]] const core::DriftFilter& driftFilter() const { return filter_; }
  /// \brief Dead-reckoned lateral drift of continuous mode (+ = left), metres.
  [[nodiscard]] double lateralEstimate_m() const { return lateral_m_; }
  /// \brief Heading target of continuous mode relative to the taught heading, radians.
  [[nodiscard]] double headingOffsetTarget_rad() const { return heading_offset_rad_; }
  /// \brief Manoeuvres started (paper mode) since start().
  [[nodiscard]] int maneuverCount() const { return maneuver_count_; }
  /// \brief Lost locks that asked for a time zero (continuous mode) since start().
  [[nodiscard]] int reacquireCount() const { return reacquire_count_; }
  /// \brief Route metres per odometry metre (visual correspondence; 1 otherwise).
  [[nodiscard]] double distanceScale() const { return feedback_.distance_scale; }
  /// \brief The clock of time correspondence at the last command: seconds along the profile.
  [[nodiscard]] double profileTime_s() const { return feedback_.profile_time_s; }

 private:
  enum class ManeuverPhase : std::uint8_t { kDrive, kTurn };
  struct ProfileCommand {
    msg::Twist out;          // the command
    double speed_mps = 0.0;  // the forward speed the profile asks for here (0: none)
  };
  [[nodiscard]] ProfileCommand profileCommand(const msg::Odometry& odometry);
  [[nodiscard]] msg::Twist maneuverCommand(const msg::Pose2& now, double speed_mps);
  // Continuous mode: the turn rate the heading loop adds at \a offset_rad after \a ds_m metres.
  [[nodiscard]] double steer(double offset_rad, double ds_m);
  void startManeuver(const msg::Pose2& now, double delta_theta_deg, double delta_y_m);
  void steerToEstimate(const msg::DriftEstimate& estimate);
  // Visual correspondence: the estimate's teach distance into the distance scale.
  void scaleDistance(const msg::DriftEstimate& estimate);
  // Continuous mode with the drift filter: the estimate's readings into the filter.
  void filterEstimate(const msg::DriftEstimate& estimate);
  // Continuous mode with the drift filter: odometry prediction over ds_m (at odometry distance
  // odometry_distance_m since the start, driving at speed_mps) and the turn rate it steers.
  [[nodiscard]] double steerFilter(double offset_rad, double ds_m, double odometry_distance_m,
                                   double speed_mps);
  // Continuous mode with the drift filter: the taught heading it believes in odometry's frame,
  // \a offset_rad (θ_odom − θ_taught at its last prediction) − ψ, within max_heading_offset.
  [[nodiscard]] double believedTaughtOffset_rad(double offset_rad) const;
  // The filter's state (and the last readings' verdicts) into the published feedback.
  void publishFilter(msg::FilterVerdict shift, msg::FilterVerdict ground);
  void countLostLock();
  void timeZero();
  void publish(std::int64_t now_ns);

  core::DivsParams divs_;
  NavParams nav_;
  const Route* route_ = nullptr;
  ProfileCursor cursor_;
  msg::Odometry origin_;
  DrivingState state_ = DrivingState::kIdle;
  bool ground_steers_ = false;
  msg::DrivingFeedback feedback_;

  double heading_offset_rad_ = 0.0;  // target of (θ_odom − θ_taught), continuous mode
  double correction_turn_radps_ = 0.0;
  msg::Pose2 maneuver_goal_;
  ManeuverPhase maneuver_phase_ = ManeuverPhase::kDrive;
  int maneuver_count_ = 0;
  int unusable_run_ = 0;  // unusable estimates in a row (continuous mode)
  int reacquire_count_ = 0;
  double lateral_sum_m_rad_ = 0.0;   // Σ ds · (θ_odom − θ_taught), since the start
  double lateral_distance_m_ = 0.0;  // Σ ds since the start
  double last_distance_m_ = 0.0;
  bool lateral_locked_ = false;  // the first confident estimate has set lateral_m_
  double lateral_m_ = 0.0;       // dead-reckoned lateral drift, + = left, metres

  bool scales_distance_ = false;  // visual correspondence, paper or continuous mode
  bool scales_route_ = false;     // ... and a route with no turn above pause_turn_rate
  core::DistanceScale distance_scale_;
  double route_distance_m_ = 0.0;  // distance along the route at the last command (monotonic)

  bool filter_steers_ = false;  // continuous mode with NavParams::drift_filter
  core::DriftFilterParams filter_params_;
  core::DriftFilter filter_;
  double filter_offset_rad_ = 0.0;  // θ_odom − θ_taught at the filter's last prediction
  double filter_distance_m_ = 0.0;  // odometry distance since the start at that prediction
  msg::DriftFilterState filter_state_;
};

}  // namespace divsnav::nav
