#pragma once

#include <cstdint>
#include <string_view>

#include "divsnav/msg/geometry.h"

/// \file
/// \brief The messages the pipeline's stages and threads hand each other, declared once.
///
/// Every message is a plain fixed-size struct (trivially copyable, no pointers), so it can go
/// through a lock-free ring, be written to the flight recorder as one channel per type (the
/// type's kTopic) and be plotted. Every message carries `timestamp_ns`: CLOCK_MONOTONIC
/// nanoseconds on the robot, simulated time in the simulator. Units are in the field names.

namespace divsnav::msg {

/// \brief Metadata of one camera frame (the pixels travel beside it, borrowed).
struct FrameMeta {
  static constexpr std::string_view kTopic = "/camera/frame";
  std::int64_t timestamp_ns = 0;  ///< capture time
  std::uint64_t sequence = 0;     ///< driver sequence number (gaps: dropped frames)
  std::int32_t width_px = 0;
  std::int32_t height_px = 0;
};

/// \brief What the wheel encoders say at one instant (dead reckoning, odometry frame).
struct Odometry {
  static constexpr std::string_view kTopic = "/odometry";
  std::int64_t timestamp_ns = 0;  ///< time of the encoder sample
  double distance_m = 0.0;        ///< path length travelled, non-decreasing, metres
  Pose2 pose;                     ///< dead-reckoned pose, odometry frame
};

/// \brief Outcome of an estimate, per selected frame that reached the estimator.
enum class EstimateStatus : std::uint8_t {
  /// The DiVS stream holds fewer than w binary images since the last time zero, or the teach
  /// recorded no change vector here (it paused and refilled: EstimationStage) — no estimate.
  kFilling,
  kNoEstimate,  ///< a shift vector came out, but a flat one (or an all-zero difference)
  kEstimate,    ///< a drift estimate
};

/// \brief What happened to a frame in the estimation stage.
enum class FrameUse : std::uint8_t {
  kNotRunning,         ///< no replay running (idle or finished): ignored
  kRefused,            ///< no pixels or not the configured size: never estimated from
  kSkipped,            ///< not selected (less than q metres since the last selected frame,
                       ///< or captured before the replay began)
  kDiscardedManeuver,  ///< selected while the paper manoeuvre drives: discarded (Fig. 6)
  kDiscardedTurn,      ///< selected while the taught or commanded turn rate is too high
  kPushed,             ///< selected and fed to the DiVS stream
};

/// \brief What became of one measurement offered to continuous mode's drift filter.
enum class FilterVerdict : std::uint8_t {
  kNone,      ///< none offered with this estimate
  kAccepted,  ///< within the Mahalanobis gate: it updated the state
  kRejected,  ///< outside the gate: ignored as an outlier
};

/// \brief Continuous mode's drift filter (core::DriftFilter) after one estimate: the state it
/// steers on and what it made of the estimate's two measurements. All zero (kNone) when the
/// filter does not steer (other modes, or NavParams::drift_filter off).
struct DriftFilterState {
  double heading_rad = 0.0;      ///< ψ: heading error, + = turned left of the taught heading
  double lateral_m = 0.0;        ///< y: lateral offset, + = left of the path
  double heading_std_rad = 0.0;  ///< standard deviation of ψ
  double lateral_std_m = 0.0;    ///< standard deviation of y
  /// b: the odometry's heading-drift rate (turn per metre it does not see, + = left), rad/m
  double bias_rad_per_m = 0.0;
  double bias_std_rad_per_m = 0.0;              ///< standard deviation of b, rad/m
  FilterVerdict shift = FilterVerdict::kNone;   ///< the image shift's verdict
  FilterVerdict ground = FilterVerdict::kNone;  ///< the floor's verdict
  double shift_mahalanobis2 = 0.0;   ///< the shift's innovation² / its variance (when offered)
  double ground_mahalanobis2 = 0.0;  ///< the floor's innovation² / its variance (when offered)
};

/// \brief The estimation stage's output for one camera frame: the drift estimate (Fig. 5, 8)
/// when one came out, and what the driving stage needs to act on it.
struct DriftEstimate {
  static constexpr std::string_view kTopic = "/divs/drift_estimate";
  std::int64_t timestamp_ns = 0;      ///< capture time of the frame
  std::uint64_t selection_index = 0;  ///< selected frames before this one since the start
  std::uint32_t time_zero_epoch =
      0;  ///< the time zero the stream had reached (see DrivingFeedback)
  FrameUse use = FrameUse::kNotRunning;
  EstimateStatus status = EstimateStatus::kFilling;  ///< when use == kPushed
  bool low_confidence = false;     ///< the low-confidence fault is raised after this frame
  std::uint64_t teach_index = 0;   ///< corresponding teach vector (kEstimate)
  std::int32_t shift_columns = 0;  ///< selected shift s, change-vector columns (kEstimate)
  double confidence = 0.0;         ///< its confidence, 0 … 1 (kEstimate)
  double delta_theta_deg = 0.0;    ///< Δθ of the clipped law, + = robot turned left (kEstimate)
  double delta_y_m = 0.0;          ///< Δy of the clipped law, + = robot left of the path
  double distance_m = 0.0;         ///< odometry distance at capture since the replay start
  Pose2 pose;                      ///< odometry pose at capture, relative to the replay start
  /// Heading (odometry − taught) the estimate is relative to: the stabilisation anchor, or the
  /// mean over the frames in the change image. Radians.
  double reference_offset_rad = 0.0;
  /// Mean odometry distance since the replay start of the frames in the change image (where
  /// its readings were taken), metres.
  double reference_distance_m = 0.0;
  bool ground_valid = false;          ///< a floor comparison came with the estimate
  double ground_lateral_m = 0.0;      ///< its look-ahead lateral offset L = y + X_g·ψ, + = left
  double ground_confidence = 0.0;     ///< its confidence, 0 … 1
  double ground_reference_rad = 0.0;  ///< heading offset the floor grid was read in, radians
  double ground_lookahead_m = 0.0;    ///< X_g: the look-ahead distance of L, metres
  /// The drift filter as the driving stage last published it (DrivingFeedback::filter) when
  /// this frame was processed: its state after the estimate before this one.
  DriftFilterState filter;
};

/// \brief The driving stage's state as the estimation stage needs it: the only way driving
/// talks back to estimation. Published after every driving step.
struct DrivingFeedback {
  static constexpr std::string_view kTopic = "/divs/driving_feedback";
  std::int64_t timestamp_ns = 0;
  std::uint64_t sequence = 0;         ///< driving steps taken since the start
  std::uint32_t time_zero_epoch = 0;  ///< a new value: the stream restarts at the next frame
  bool running = false;               ///< a replay is being driven (not idle, not finished)
  bool discard_frames = false;        ///< the paper manoeuvre drives: selected frames are discarded
  double heading_offset_target_rad = 0.0;  ///< continuous mode's target of θ_odom − θ_taught
  double correction_turn_radps = 0.0;      ///< turn rate the last command added to the taught
  /// Clock of time correspondence (eq. 12): time along the taught profile. At time t ≥
  /// profile_clock_since_ns it reads profile_time_s + profile_time_rate · (t − since).
  double profile_time_s = 0.0;
  double profile_time_rate = 0.0;
  std::int64_t profile_clock_since_ns = 0;
  bool profile_clock_running = false;  ///< false until the first command
  DriftFilterState filter;             ///< continuous mode's drift filter after the last estimate
  /// Metres along the taught route per metre of replay odometry: visual correspondence's
  /// estimate of the odometry's distance error (core::DistanceScale); exactly 1 otherwise.
  /// Distance along the route = odometry distance since the start × this.
  double distance_scale = 1.0;
};

/// \brief Who a velocity command came from.
enum class CommandSource : std::uint8_t {
  kReplay,    ///< the driving stage
  kOperator,  ///< another commander on the bus (teach)
  kSafety,    ///< a stop: idle, fault or end of route
};

/// \brief A body velocity command.
struct VelocityCommand {
  static constexpr std::string_view kTopic = "/control/velocity_command";
  std::int64_t timestamp_ns = 0;
  Twist twist;
  CommandSource source = CommandSource::kReplay;
};

/// \brief Wheel velocity set-points as sent to the motor controller.
struct WheelSetpoint {
  static constexpr std::string_view kTopic = "/control/wheel_setpoint";
  std::int64_t timestamp_ns = 0;
  WheelPair wheel_speed_radps;  ///< positive drives forward
};

/// \brief One tick of the fixed-rate command loop, as the flight recorder logs it.
struct LoopTiming {
  static constexpr std::string_view kTopic = "/daemon/loop_timing";
  std::int64_t timestamp_ns = 0;  ///< the tick's deadline
  std::int64_t wake_late_ns = 0;  ///< how late the loop woke after its deadline (< 0: a send
                                  ///< between periods, for a new estimate)
  std::int64_t capture_to_command_ns = 0;  ///< frame receipt → the command it led to (0: none)
  std::int64_t estimation_ns = 0;          ///< the estimation stage's wall time for it (0: none)
  std::uint32_t overruns = 0;              ///< periods missed before this tick
};

/// \brief A CAN frame as it went over the bus (the flight recorder's raw CAN channel).
struct CanFrameRecord {
  static constexpr std::string_view kTopic = "/can/frames";
  std::int64_t timestamp_ns = 0;  ///< receive time (rx) or send time (tx)
  std::uint32_t id = 0;           ///< identifier without flag bits
  std::uint8_t dlc = 0;           ///< data length, 0 … 8
  bool extended = false;          ///< 29-bit identifier
  bool error = false;             ///< an error frame
  bool transmitted = false;       ///< sent by divsd (false: received)
  std::uint8_t data[8] = {};
};

/// \brief A route's teach began or ended, or its replay began (the flight log's route
/// record: what a review pairs a replay with).
struct RouteEvent {
  static constexpr std::string_view kTopic = "/daemon/route";
  enum class Kind : std::uint8_t { kTeachStarted, kTeachSaved, kTeachFailed, kReplayStarted };
  std::int64_t timestamp_ns = 0;
  Kind kind = Kind::kTeachStarted;
  bool complete = false;     ///< kTeachSaved, kReplayStarted: the route is whole
  char route[65] = {};       ///< its name, [A-Za-z0-9_-]{1,64}, NUL-terminated
  std::uint64_t frames = 0;  ///< kTeachSaved, kReplayStarted: selected frames in the route
  double length_m = 0.0;     ///< kTeachSaved, kReplayStarted: the route's length
};

/// \brief The simulator's ground truth at one control tick (divs-sim's flight log only).
struct GroundTruth {
  static constexpr std::string_view kTopic = "/sim/ground_truth";
  std::int64_t timestamp_ns = 0;
  Pose2 pose;                      ///< true pose, world frame
  Pose2 taught_pose;               ///< nearest pose of the taught path (replay), world frame
  double lateral_error_m = 0.0;    ///< signed distance to the taught path, + = left (replay)
  double heading_error_deg = 0.0;  ///< heading minus the taught heading there (replay)
  bool replay = false;             ///< false: the teach
};

/// \brief The daemon's modes (DESIGN.md §4, `status --json` key `mode`).
enum class Mode : std::uint8_t { kIdle, kTeaching, kReplaying, kPaused, kFault };

/// \brief Fault kinds (DESIGN.md §4).
enum class FaultKind : std::uint8_t {
  kCameraStale,
  kOdometryStale,
  kHeartbeatLost,
  kBusOff,
  kLowConfidence,
};

/// \brief A mode transition.
struct ModeChange {
  static constexpr std::string_view kTopic = "/daemon/mode";
  std::int64_t timestamp_ns = 0;
  Mode from = Mode::kIdle;
  Mode to = Mode::kIdle;
  char reason[64] = {};  ///< NUL-terminated sentence (truncated)
};

/// \brief A fault raised or cleared.
struct Fault {
  static constexpr std::string_view kTopic = "/daemon/fault";
  std::int64_t timestamp_ns = 0;
  FaultKind kind = FaultKind::kCameraStale;
  bool active = true;    ///< raised (true) or cleared (false)
  char reason[64] = {};  ///< NUL-terminated sentence (truncated)
};

/// \brief Spelling used in logs, JSON and the control socket.
[[nodiscard]] constexpr std::string_view toString(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "idle";
    case Mode::kTeaching:
      return "teaching";
    case Mode::kReplaying:
      return "replaying";
    case Mode::kPaused:
      return "paused";
    case Mode::kFault:
      return "fault";
  }
  return "?";
}

/// \brief Spelling used in logs, JSON and the control socket.
[[nodiscard]] constexpr std::string_view toString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kCameraStale:
      return "camera_stale";
    case FaultKind::kOdometryStale:
      return "odometry_stale";
    case FaultKind::kHeartbeatLost:
      return "heartbeat_lost";
    case FaultKind::kBusOff:
      return "bus_off";
    case FaultKind::kLowConfidence:
      return "low_confidence";
  }
  return "?";
}

/// \brief Spelling used in logs and JSON.
[[nodiscard]] constexpr std::string_view toString(RouteEvent::Kind kind) {
  switch (kind) {
    case RouteEvent::Kind::kTeachStarted:
      return "teach_started";
    case RouteEvent::Kind::kTeachSaved:
      return "teach_saved";
    case RouteEvent::Kind::kTeachFailed:
      return "teach_failed";
    case RouteEvent::Kind::kReplayStarted:
      return "replay_started";
  }
  return "?";
}

}  // namespace divsnav::msg
