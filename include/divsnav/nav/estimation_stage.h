#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/core/column_remap.h"
#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/frame_selector.h"
#include "divsnav/core/ground_lateral_estimator.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/core/image_view.h"
#include "divsnav/core/params.h"
#include "divsnav/msg/messages.h"
#include "divsnav/nav/driving_stage.h"
#include "divsnav/nav/frame_input.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/parallel_runner.h"
#include "divsnav/nav/route.h"

namespace divsnav::nav {

/// \brief The drift-estimate message fields of \a result (status, teach index, shift,
/// confidence, Δθ, Δy; the rest left as they are in \a out).
void fillEstimate(const core::DriftResult& result, msg::DriftEstimate& out);

/// \brief Where continuous mode's drift filter (\a feedback's filter state and heading target)
/// expects the floor's look-ahead lateral offset L of a grid read in the reference heading
/// \a reference_rad (odometry − taught, radians) \a lookahead_m ahead: L = y + X_g·ψ_ref, with
/// ψ_ref = reference − the taught heading the filter believes (heading_offset_target_rad).
/// Metres, + = left. The drift b·l since the filter's last prediction (millimetres of L) is
/// left out.
[[nodiscard]] double expectedGroundLateral_m(const msg::DrivingFeedback& feedback,
                                             double reference_rad, double lookahead_m);

/// \brief Phase of the estimation stage.
enum class EstimationState : std::uint8_t {
  kIdle,      ///< no replay running
  kFilling,   ///< the stream refills after a time zero (w binary images needed)
  kTracking,  ///< estimates come out every pushed frame
  kPaused,    ///< taught or commanded turn rate above the threshold: frames discarded
};

/// \brief The replay's estimation stage: camera frames in, drift estimates out.
///
/// Per frame: frame selection by travelled distance (core::FrameSelector), heading
/// stabilisation (continuous mode, NavParams::stabilize: every column is remapped by the
/// odometry heading change since the last time zero), the DiVS stream and drift estimator
/// (correspondence, WINC, hill climbing, clipped law: core::DriftEstimator), the floor profile
/// (core::GroundProfile, continuous mode with ground_weight > 0) and its lateral comparison, and
/// the low-confidence fault: raised when the frames fed to the stream over
/// NavParams::low_confidence_distance_m brought no usable estimate.
///
/// It never steers and never calls into the driving stage; the driving stage talks back only
/// through msg::DrivingFeedback (step(feedback)): a new time_zero_epoch restarts the stream at
/// the next frame, discard_frames discards selected frames (the paper manoeuvre), the heading
/// target is the floor grid's reference, the correction turn rate can pause estimation, and
/// the profile clock gives time correspondence.
///
/// State machine: idle →start()→ filling →(w binary images)→ tracking; filling|tracking
/// →(turn)→ paused →(turn over: a time zero)→ filling; any →(new epoch)→ filling; any
/// →(feedback not running, stop())→ idle.
///
/// configure() allocates; start(), stop() and both step() overloads are real-time safe (no
/// allocation, no I/O, no lock), O(1) per call amortised, independent of the route length.
/// Not thread-safe: one thread calls all methods.
class EstimationStage {
 public:
  EstimationStage() = default;
  EstimationStage(const EstimationStage&) = delete;
  EstimationStage& operator=(const EstimationStage&) = delete;
  EstimationStage(EstimationStage&&) = delete;
  EstimationStage& operator=(EstimationStage&&) = delete;
  ~EstimationStage() = default;

  /// \brief Runs the image's and the floor's pieces of each step through \a runner (at the
  /// same time, where it can; the results are the same bit for bit), or one after the other on
  /// the caller's thread when nullptr (the default). \a runner outlives the stage's steps.
  void setParallelRunner(ParallelRunner* runner) { runner_ = runner; }

  /// \brief Prepares for \a width × \a height frames. \return std::nullopt or why not.
  [[nodiscard]] std::optional<std::string> configure(const core::DivsParams& divs,
                                                     const NavParams& nav, int width, int height);

  /// \brief Begins estimating against \a route (borrowed; must outlive the replay) from
  /// \a origin. \return false when the route cannot be replayed: startRefusal() says why.
  [[nodiscard]] bool start(const Route* route, const msg::Odometry& origin);
  /// \brief Why the last start() refused (a static sentence), or nullptr.
  [[nodiscard]] const char* startRefusal() const { return start_refusal_; }
  /// \brief Ends the replay: frames are ignored until the next start().
  void stop();

  /// \brief Takes the driving stage's latest state (see the class description).
  void step(const msg::DrivingFeedback& feedback);
  /// \brief Processes one camera frame at \a now_ns. \return what came of it.
  [[nodiscard]] msg::DriftEstimate step(const FrameInput& frame, std::int64_t now_ns);

  [[nodiscard]] EstimationState state() const { return state_; }
  /// \brief The time zero the stream has reached (compare DrivingFeedback::time_zero_epoch).
  [[nodiscard]] std::uint32_t timeZeroEpoch() const { return applied_epoch_; }
  /// \brief True when the floor steers this replay (continuous mode, ground_weight > 0, a
  /// ground profile configured and a route that carries ground vectors). Set by start().
  [[nodiscard]] bool groundSteers() const { return ground_active_; }
  [[nodiscard]] bool lowConfidence() const { return low_confidence_; }
  /// \brief Frames refused (no pixels or not the configured size) since configure().
  [[nodiscard]] std::uint64_t refusedFrames() const { return refused_frames_; }
  /// \brief The shift vector behind the last estimate (2d−1 values, index s + d − 1).
  [[nodiscard]] std::span<const double> shiftVector() const { return estimator_.shiftVector(); }
  [[nodiscard]] const core::DriftEstimator& estimator() const { return estimator_; }
  /// \brief core::DivsStream::sampleChangeImage() on the DiVS stream, for the flight log
  /// (after configure(), which turns it off; allocates).
  void sampleChangeImage(int step) { estimator_.sampleChangeImage(step); }
  [[nodiscard]] const core::GroundProfile& ground() const { return ground_; }

 private:
  // Selection and the reasons not to estimate from a frame; true when it goes to the stream,
  // with its taught sample and the distance since the last selected frame.
  [[nodiscard]] bool admit(const FrameInput& frame, msg::DriftEstimate& out,
                           ProfileCursor::Sample& taught, double& ds_m);
  // Stabilisation, the DiVS stream, the drift estimator and the floor for an admitted frame.
  void push(const FrameInput& frame, const ProfileCursor::Sample& taught, double ds_m,
            msg::DriftEstimate& out);
  void timeZero();
  // What a time zero restarts besides the estimator: selection, floor, heading window, anchor.
  void restartStream();
  [[nodiscard]] bool turning(double taught_turn_radps) const;
  // True when the teach recorded no change vector around \a distance_m along the route: the
  // vectors before and after it lie further apart than half a stream (w/2 selected frames:
  // the teach paused and refilled between them) and distance_m is more than a few selected
  // frames from both. Monotonic cursor: amortised O(1) for non-decreasing distances.
  [[nodiscard]] bool inTeachGap(double distance_m);
  // The column map that turns a frame by delta_rad (the stream applies it row by row).
  [[nodiscard]] const core::ColumnRemap& stabilize(double delta_rad);
  // Pushes the frame into the window of heading offsets; returns the estimate's reference.
  [[nodiscard]] double pushOffset(double offset_rad);
  // The odometry distance of the frame into the ring beside its offset; the mean distance of
  // the frames in the ring (where the estimate's readings were taken), metres.
  [[nodiscard]] double pushDistance(double distance_m);
  // Feeds the floor stream; true when its vector is ready to compare.
  [[nodiscard]] bool pushGround(const core::ImageView& frame, double offset_rad);
  // Updates the low-confidence fault with one pushed frame of \a ds_m metres.
  void judgeConfidence(const core::DriftResult& result, double ds_m);
  // Where the drift filter expects the floor's L (expectedGroundLateral_m()), metres: the floor
  // comparison searches around it as well as around 0. 0 when the filter does not steer.
  [[nodiscard]] double groundSearchCentre_m() const;
  void compareGround(std::size_t teach_index, msg::DriftEstimate& out);

  core::DivsParams divs_;
  NavParams nav_;
  bool configured_ = false;
  ParallelRunner* runner_ = nullptr;  // not owned; nullptr: both pieces on the caller's thread
  int width_ = 0;
  int height_ = 0;
  core::DriftEstimator estimator_;
  core::FrameSelector selector_;
  core::GroundProfile ground_;
  core::GroundLateralEstimator ground_estimator_;
  std::vector<core::ChangeValue> ground_teach_;  // decoded teach ground vector
  bool ground_active_ = false;
  bool ground_pending_ = true;         // the ground stream restarts at the next frame
  bool centres_ground_ = false;        // the floor search centres on the drift filter's L as well
  double ground_reference_rad_ = 0.0;  // heading offset the floor grid is read in

  const Route* route_ = nullptr;
  const char* start_refusal_ = nullptr;
  ProfileCursor cursor_;
  std::size_t gap_cursor_ = 0;  // teach vector at or before the last inTeachGap() distance
  // Distance along the route of the last selected frame: odometry's, times the driving
  // stage's distance scale (visual correspondence).
  double route_distance_m_ = 0.0;
  msg::Odometry origin_;
  msg::DrivingFeedback feedback_;
  std::uint32_t applied_epoch_ = 0;
  EstimationState state_ = EstimationState::kIdle;
  std::uint64_t refused_frames_ = 0;
  std::uint64_t selection_index_ = 0;   // selected frames since the start (eq. 11)
  double last_frame_distance_m_ = 0.0;  // distance of the last selected frame
  double unusable_distance_m_ = 0.0;    // stream-fed distance since the last usable estimate
  bool low_confidence_ = false;

  // Odometry heading, relative to the taught heading at the same distance, of the frames
  // pushed since the last time zero (ring of w + 1 entries).
  std::vector<double> window_offset_rad_;
  std::vector<double> window_distance_m_;  // their odometry distances since the replay start
  int window_head_ = 0;
  int window_count_ = 0;

  // Heading stabilisation (continuous mode with NavParams::stabilize): anchor offset, column
  // map and the remapper that holds the remapped frame.
  bool stabilizing_ = false;
  bool anchor_pending_ = true;
  double anchor_offset_rad_ = 0.0;
  double focal_px_ = 0.0;
  std::vector<int> source_column_;
  std::vector<double> column_tangent_;  // per column u: (u + ½ − width/2) / focal_px_
  core::ColumnRemap remap_;
};

}  // namespace divsnav::nav
