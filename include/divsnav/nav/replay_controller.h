#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/frame_selector.h"
#include "divsnav/core/ground_lateral_estimator.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/image_view.h"
#include "divsnav/core/params.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/nav/route.h"

namespace divsnav::nav {

/// \brief Phase of a replay (see ReplayController).
enum class ReplayState {
  kIdle,      ///< not started
  kFilling,   ///< driving the taught profile, the stream refilling after a time zero (blind)
  kTracking,  ///< estimates arriving every selected frame
  kManeuver,  ///< paper mode: driving to the manoeuvre's goal pose, frames discarded
  kPaused,    ///< taught or commanded turn rate above the threshold, frames discarded
  kFinished,  ///< the taught distance has been driven; the command is zero
};

[[nodiscard]] const char* toString(ReplayState state);

/// \brief What the replay did with one camera frame (for logs, plots and tests).
struct ReplayFrameInfo {
  bool refused = false;                    ///< no pixels or not the configured size: unused
  bool selected = false;                   ///< the frame was selected (q metres since the last one)
  bool pushed = false;                     ///< it fed the DiVS stream (not discarded)
  bool estimate = false;                   ///< a new drift estimate came out of it
  bool no_estimate = false;                ///< a shift vector came out of it, but a flat one
  std::size_t teach_index = 0;             ///< corresponding teach vector (when estimate)
  int shift_columns = 0;                   ///< selected shift s (when estimate)
  double confidence = 0.0;                 ///< its confidence (when estimate)
  double delta_theta_deg = 0.0;            ///< Δθ of the clipped law (when estimate)
  double delta_y_m = 0.0;                  ///< Δy of the clipped law (when estimate)
  bool maneuver_started = false;           ///< paper mode: this estimate started a manoeuvre
  bool ground_valid = false;               ///< a floor comparison came with the estimate
  double ground_lateral_m = 0.0;           ///< its look-ahead lateral offset L (+ = left)
  double ground_confidence = 0.0;          ///< its confidence
  bool low_confidence = false;             ///< the low-confidence fault is raised after it
  ReplayState state = ReplayState::kIdle;  ///< state after the frame
};

/// \brief The replay step of teach-and-replay: drives a taught Route by itself and steers to
/// cancel the drift DiVS estimates. The daemon and the simulator run this same class.
///
/// Two entry points, which may run at different rates on the same thread:
/// - onFrame() with every camera frame and the odometry at its capture time: frame selection,
///   the DiVS stream and the per-frame method (core::DriftEstimator: correspondence by
///   distance, WINC, hill climbing, clipped law), and the control mode's reaction;
/// - command() at the motor loop rate with the latest odometry: the velocity command.
///
/// Motion follows the taught velocity profile indexed by travelled distance. Control modes:
/// - open loop: nothing else (the baseline);
/// - paper: when |s| ≥ NavParams::maneuver_min_shift_columns the robot drives to the relative
///   goal pose (x + L, y − Δy, θ − Δθ) — towards the goal point, then an in-place turn to the
///   goal heading — discarding frames; at the goal it declares a time zero and drives blind
///   until w binary images exist again;
/// - continuous: each estimate sets a heading target θ_ref − Δθ − k_y·Δy, blended into a
///   running target kept relative to the taught heading; a capped proportional heading loop
///   adds its turn rate to the taught one. No blind phases. With NavParams::stabilize the
///   frames are heading-stabilised before the stream sees them: every column is remapped by
///   the odometry heading change δ since the last time zero (u_src = c + f·tan(atan((u − c)/f)
///   + δ), pixels outside the frame are 0), so the stream sees a camera that kept the anchor
///   heading and θ_ref is that anchor; without it θ_ref is the mean odometry heading over the
///   frames in the change image. Optionally (NavParams::lateral_lookahead_m > 0) the lateral
///   drift the heading error has caused is dead-reckoned and steered out over the lookahead:
///   at the first confident estimate y = Σ ds·(offset − target) over the blind start, then
///   y += ds·sin(offset − target) with the target of the moment. Estimates below
///   NavParams::track_confidence do not steer; NavParams::reacquire_estimates of them in a row mean
///   the lock is lost: a time zero.
///   Beyond the paper, when the route carries ground vectors (core::GroundProfile) and
///   NavParams::ground_weight > 0, the floor steers too: each frame's floor grid is read in a
///   reference heading (the heading target when the ground stream last restarted; it restarts
///   when the target moves more than NavParams::ground_rebase_deg away), compared with the
///   teach's (core::GroundLateralEstimator) to give the look-ahead offset L = y + X_g·ψ, and
///   the heading target blends in reference − atan(L / X_g) with that weight — aiming the
///   look-ahead point at the path makes a sideways offset decay over about X_g / weight metres,
///   which far scenery alone cannot (Fig. 11). It is used only while its confidence reaches
///   NavParams::ground_confidence and the shift's target is within NavParams::ground_gate_deg
///   of the reference; it replaces the dead-reckoned lateral correction.
/// The floor is sampled only where it steers (continuous mode, ground_weight > 0).
/// Estimation pauses (frames discarded) while the taught or commanded turn rate exceeds
/// NavParams::pause_turn_rate_radps and resumes with a time zero. When the taught length has
/// been driven the replay finishes and commands zero.
///
/// Correspondence (core::DivsParams::correspondence): by distance since the start; by
/// selection index (every selected frame counts, the discarded ones too, and pairs with the
/// teach vector of the nearest teach selection index); by time along the taught profile — a
/// clock that runs with the commanded progress along the profile, out.linear / taught speed
/// (1 while the profile is driven, less while a manoeuvre creeps forward, 0 while it turns in
/// place), since manoeuvres are time the teach never spent; or visually around the distance.
///
/// Safety: a frame of another size than the configured one is refused and counted, never
/// estimated. A flat shift vector (a frozen or blank camera, darkness) is no estimate and
/// never steers. When the frames fed to the stream over NavParams::low_confidence_distance_m
/// brought no usable estimate (valid and at least NavParams::min_confidence — continuous mode:
/// also NavParams::track_confidence), lowConfidence() is raised until the next usable one: a
/// fault the caller acts on (the daemon stops the robot).
///
/// State machine: idle →start()→ filling →(w binary images)→ tracking →(paper: |s| ≥ 1)→
/// manoeuvre →(goal reached)→ filling …; any moving state →(turn)→ paused →(turn over)→
/// filling; any state →(taught length driven)→ finished; start() restarts.
///
/// configure() allocates; start(), onFrame() and command() are real-time safe (no allocation,
/// no I/O, no lock) and cost O(1) per call amortised, independent of the route length.
/// Not thread-safe: call all methods from one thread.
class ReplayController {
 public:
  ReplayController() = default;
  ReplayController(const ReplayController&) = delete;
  ReplayController& operator=(const ReplayController&) = delete;

  /// \brief Prepares for \a width × \a height frames. \return std::nullopt or why not.
  [[nodiscard]] std::optional<std::string> configure(const core::DivsParams& divs,
                                                     const NavParams& nav, int width, int height);

  /// \brief Begins replaying \a route (borrowed; must outlive the replay and not be empty,
  /// taught with compatible parameters: nav::incompatibility()) from \a origin.
  /// \return false when the route cannot be replayed; startRefusal() says why.
  [[nodiscard]] bool start(const Route* route, const OdometrySample& origin);
  /// \brief Why the last start() refused (a static sentence), or nullptr after a start.
  [[nodiscard]] const char* startRefusal() const { return start_refusal_; }

  /// \brief Processes one camera frame captured at \a odometry.
  ReplayFrameInfo onFrame(const core::ImageView& frame, const OdometrySample& odometry);

  /// \brief The velocity command for the latest \a odometry.
  [[nodiscard]] VelocityCommand command(const OdometrySample& odometry);

  [[nodiscard]] ReplayState state() const { return state_; }
  [[nodiscard]] bool finished() const { return state_ == ReplayState::kFinished; }
  /// \brief The shift vector behind the last estimate (2d−1 values, index s + d − 1).
  [[nodiscard]] std::span<const double> shiftVector() const { return estimator_.shiftVector(); }
  /// \brief Dead-reckoned lateral drift of continuous mode (+ = left), metres.
  [[nodiscard]] double lateralEstimate_m() const { return lateral_m_; }
  /// \brief Heading target of continuous mode relative to the taught heading, radians.
  [[nodiscard]] double headingOffsetTarget_rad() const { return heading_offset_rad_; }
  /// \brief Number of manoeuvres started (paper mode).
  [[nodiscard]] int maneuverCount() const { return maneuver_count_; }
  /// \brief Number of lost locks that forced a time zero (continuous mode).
  [[nodiscard]] int reacquireCount() const { return reacquire_count_; }
  /// \brief True while the low-confidence fault is raised (see the class description).
  [[nodiscard]] bool lowConfidence() const { return low_confidence_; }
  /// \brief Frames onFrame() refused since configure().
  [[nodiscard]] std::uint64_t refusedFrames() const { return refused_frames_; }
  /// \brief The clock of time correspondence: time along the taught profile, seconds.
  [[nodiscard]] double profileTime_s() const { return profile_time_s_; }
  [[nodiscard]] const core::DriftEstimator& estimator() const { return estimator_; }
  [[nodiscard]] const core::GroundProfile& ground() const { return ground_; }
  /// \brief True when the floor's look-ahead offset steers (continuous mode, a weight above 0,
  /// a ground profile configured and a route that carries ground vectors).
  [[nodiscard]] bool groundSteers() const { return ground_active_; }

 private:
  enum class ManeuverPhase { kDrive, kTurn };

  struct ProfileCommand {
    VelocityCommand out;     // the command
    double speed_mps = 0.0;  // the forward speed the profile asks for here (0: none)
  };
  [[nodiscard]] ProfileCommand profileCommand(const OdometrySample& odometry);
  // The time correspondence's profile clock at \a timestamp_ns (not before the last command).
  [[nodiscard]] double profileTimeAt_s(std::int64_t timestamp_ns) const;
  // Continuous mode: one more estimate that cannot steer; reacquire_estimates in a row are a
  // lost lock (a time zero).
  void countLostLock();
  void timeZero();
  [[nodiscard]] bool turning(double taught_turn_radps) const;
  void startManeuver(const Pose2& now, double delta_theta_deg, double delta_y_m);
  [[nodiscard]] VelocityCommand maneuverCommand(const Pose2& now, double speed_mps);

  core::DivsParams divs_;
  NavParams nav_;
  bool configured_ = false;
  core::DriftEstimator estimator_;
  core::GroundProfile ground_;
  core::GroundLateralEstimator ground_estimator_;
  std::vector<core::ChangeValue> ground_teach_;  // decoded teach ground vector
  bool ground_active_ = false;  // continuous, ground_weight > 0, the route has ground vectors
  bool ground_pending_ = true;  // the ground stream restarts at the next frame
  double ground_reference_rad_ = 0.0;  // heading offset the floor grid is read in
  core::FrameSelector selector_;
  const Route* route_ = nullptr;
  const char* start_refusal_ = nullptr;
  std::uint64_t refused_frames_ = 0;
  std::size_t selection_index_ = 0;   // selected frames since the start (eq. 11)
  double profile_time_s_ = 0.0;       // time along the taught profile (eq. 12)
  double profile_time_rate_ = 0.0;    // its rate at the last command
  std::int64_t last_command_ns_ = 0;  // odometry time of the last command
  bool have_last_command_ = false;
  double unusable_distance_m_ = 0.0;    // stream-fed distance since the last usable estimate
  double last_frame_distance_m_ = 0.0;  // distance of the last selected frame
  bool low_confidence_ = false;
  ProfileCursor frame_cursor_;
  ProfileCursor command_cursor_;
  OdometrySample origin_;
  ReplayState state_ = ReplayState::kIdle;

  // Odometry heading, relative to the taught heading at the same distance, of the frames
  // pushed since the last time zero (ring of w entries): the reference of an estimate.
  std::vector<double> window_offset_rad_;
  int window_head_ = 0;
  int window_count_ = 0;

  double heading_offset_rad_ = 0.0;  // target of (θ_odom − θ_taught), continuous mode

  // Heading stabilisation (continuous mode): anchor offset and the remapped frame.
  bool anchor_pending_ = true;
  double anchor_offset_rad_ = 0.0;
  double focal_px_ = 0.0;
  std::vector<int> source_column_;
  std::vector<std::uint8_t> stabilized_;
  int width_ = 0;
  int height_ = 0;
  [[nodiscard]] core::ImageView stabilize(const core::ImageView& frame, double delta_rad);
  double last_command_turn_radps_ = 0.0;

  Pose2 maneuver_goal_;
  ManeuverPhase maneuver_phase_ = ManeuverPhase::kDrive;
  int maneuver_count_ = 0;
  int low_confidence_run_ = 0;
  double lateral_sum_m_rad_ = 0.0;   // Σ ds · (θ_odom − θ_taught), since the start
  double lateral_distance_m_ = 0.0;  // Σ ds since the start
  double last_distance_m_ = 0.0;
  bool lateral_locked_ = false;  // the first confident estimate has set lateral_m_
  double lateral_m_ = 0.0;       // dead-reckoned lateral drift, + = left, metres
  int reacquire_count_ = 0;
};

}  // namespace divsnav::nav
