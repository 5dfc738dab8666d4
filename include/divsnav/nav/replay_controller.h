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
  bool selected = false;                   ///< the frame was selected (q metres since the last one)
  bool pushed = false;                     ///< it fed the DiVS stream (not discarded)
  bool estimate = false;                   ///< a new drift estimate came out of it
  std::size_t teach_index = 0;             ///< corresponding teach vector (when estimate)
  int shift_columns = 0;                   ///< selected shift s (when estimate)
  double confidence = 0.0;                 ///< its confidence (when estimate)
  double delta_theta_deg = 0.0;            ///< Δθ of the clipped law (when estimate)
  double delta_y_m = 0.0;                  ///< Δy of the clipped law (when estimate)
  bool maneuver_started = false;           ///< paper mode: this estimate started a manoeuvre
  bool ground_valid = false;               ///< a floor comparison came with the estimate
  double ground_lateral_m = 0.0;           ///< its look-ahead lateral offset L (+ = left)
  double ground_confidence = 0.0;          ///< its confidence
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
/// Estimation pauses (frames discarded) while the taught or commanded turn rate exceeds
/// NavParams::pause_turn_rate_radps and resumes with a time zero. When the taught length has
/// been driven the replay finishes and commands zero.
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
  /// with change vectors of the configured d) from \a origin.
  /// \return false when the route cannot be replayed.
  [[nodiscard]] bool start(const Route* route, const OdometrySample& origin);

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
  [[nodiscard]] const core::DriftEstimator& estimator() const { return estimator_; }
  [[nodiscard]] const core::GroundProfile& ground() const { return ground_; }
  /// \brief True when the floor's look-ahead offset steers (continuous mode, a weight above 0,
  /// a ground profile configured and a route that carries ground vectors).
  [[nodiscard]] bool groundSteers() const {
    return ground_active_ && nav_.ground_weight > 0.0 && nav_.mode == ControlMode::kContinuous;
  }

 private:
  enum class ManeuverPhase { kDrive, kTurn };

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
  bool ground_active_ = false;                   // the route carries ground vectors
  bool ground_pending_ = true;                   // the ground stream restarts at the next frame
  double ground_reference_rad_ = 0.0;            // heading offset the floor grid is read in
  core::FrameSelector selector_;
  const Route* route_ = nullptr;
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
