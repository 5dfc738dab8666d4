#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/image_view.h"
#include "divsnav/core/params.h"
#include "divsnav/nav/driving_stage.h"
#include "divsnav/nav/estimation_stage.h"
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

/// \brief The replay of teach-and-replay, both stages in lockstep on one thread: drives a taught
/// Route by itself and steers to cancel the drift DiVS estimates.
///
/// It owns an EstimationStage (frames → drift estimates) and a DrivingStage (estimates and
/// odometry → velocity commands) and runs them exactly as the daemon's threads do, handing the
/// messages over in the same order: onFrame() gives the estimation stage the driving stage's
/// latest feedback, steps it with the frame and steps the driving stage with its estimate;
/// command() steps the driving stage with the odometry. The two stages' documentation states
/// the method; this class only composes them and reports one combined ReplayState.
///
/// Safety: a frame of another size than the configured one is refused and counted, never
/// estimated. A flat shift vector (a frozen or blank camera, darkness) is no estimate and
/// never steers. lowConfidence() is the estimation stage's low-confidence fault.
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
  ReplayController(ReplayController&&) = delete;
  ReplayController& operator=(ReplayController&&) = delete;
  ~ReplayController() = default;

  /// \brief Prepares for \a width × \a height frames. \return std::nullopt or why not.
  [[nodiscard]] std::optional<std::string> configure(const core::DivsParams& divs,
                                                     const NavParams& nav, int width, int height);

  /// \brief Begins replaying \a route (borrowed; must outlive the replay and not be empty,
  /// taught with compatible parameters: nav::incompatibility()) from \a origin.
  /// \a start_heading_rad: the start check's heading offset (see DrivingStage::start()).
  /// \return false when the route cannot be replayed; startRefusal() says why.
  [[nodiscard]] bool start(const Route* route, const msg::Odometry& origin,
                           std::optional<double> start_heading_rad = std::nullopt);
  /// \brief Why the last start() refused (a static sentence), or nullptr after a start.
  [[nodiscard]] const char* startRefusal() const { return estimation_.startRefusal(); }

  /// \brief Processes one camera frame (with the odometry at its capture time).
  ReplayFrameInfo onFrame(const FrameInput& frame);
  /// \brief Processes one camera frame captured at \a odometry (stamped with its time).
  ReplayFrameInfo onFrame(const core::ImageView& frame, const msg::Odometry& odometry);
  /// \brief The estimation stage's message for the last frame given to onFrame().
  [[nodiscard]] const msg::DriftEstimate& lastEstimate() const { return last_estimate_; }

  /// \brief The velocity command for the latest \a odometry.
  [[nodiscard]] msg::Twist command(const msg::Odometry& odometry);

  [[nodiscard]] ReplayState state() const;
  [[nodiscard]] bool finished() const { return state() == ReplayState::kFinished; }
  /// \brief The shift vector behind the last estimate (2d−1 values, index s + d − 1).
  [[nodiscard]] std::span<const double> shiftVector() const { return estimation_.shiftVector(); }
  /// \brief Dead-reckoned lateral drift of continuous mode (+ = left), metres.
  [[nodiscard]] double lateralEstimate_m() const { return driving_.lateralEstimate_m(); }
  /// \brief Heading target of continuous mode relative to the taught heading, radians.
  [[nodiscard]] double headingOffsetTarget_rad() const {
    return driving_.headingOffsetTarget_rad();
  }
  /// \brief Number of manoeuvres started (paper mode).
  [[nodiscard]] int maneuverCount() const { return driving_.maneuverCount(); }
  /// \brief Number of lost locks that forced a time zero (continuous mode).
  [[nodiscard]] int reacquireCount() const { return driving_.reacquireCount(); }
  /// \brief True while the low-confidence fault is raised (see the class description).
  [[nodiscard]] bool lowConfidence() const { return estimation_.lowConfidence(); }
  /// \brief Frames onFrame() refused since configure().
  [[nodiscard]] std::uint64_t refusedFrames() const { return estimation_.refusedFrames(); }
  /// \brief The clock of time correspondence: time along the taught profile, seconds.
  [[nodiscard]] double profileTime_s() const { return driving_.profileTime_s(); }
  [[nodiscard]] const core::DriftEstimator& estimator() const { return estimation_.estimator(); }
  /// \brief EstimationStage::sampleChangeImage() (after configure(); allocates).
  void sampleChangeImage(int step) { estimation_.sampleChangeImage(step); }
  /// \brief EstimationStage::setParallelRunner(): the floor's piece of onFrame() on \a runner's
  /// second thread, as the daemon runs it (nullptr: both pieces on the caller's thread).
  void setParallelRunner(ParallelRunner* runner) { estimation_.setParallelRunner(runner); }
  [[nodiscard]] const core::GroundProfile& ground() const { return estimation_.ground(); }
  /// \brief True when the floor's look-ahead offset steers (continuous mode, a weight above 0,
  /// a ground profile configured and a route that carries ground vectors).
  [[nodiscard]] bool groundSteers() const { return estimation_.groundSteers(); }
  [[nodiscard]] const EstimationStage& estimation() const { return estimation_; }
  [[nodiscard]] const DrivingStage& driving() const { return driving_; }

 private:
  EstimationStage estimation_;
  DrivingStage driving_;
  msg::DriftEstimate last_estimate_;
  bool started_ = false;
};

/// \brief The ReplayFrameInfo of one estimation-stage output (\a state: after it).
[[nodiscard]] ReplayFrameInfo toFrameInfo(const msg::DriftEstimate& estimate, ReplayState state);

}  // namespace divsnav::nav
