#pragma once
// What the daemon's threads hand each other (DESIGN.md §3): fixed-size, trivially copyable
// structs that go through pipeline::SpscRing and pipeline::LatestSlot. Internal to divsd; the
// pipeline's own messages (msg::*) travel inside them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "divsnav/msg/messages.h"

namespace divsnav::daemon {

/// Route names: [A-Za-z0-9_-]{1,64} plus the terminating NUL.
using RouteName = std::array<char, 65>;

inline RouteName makeRouteName(const char* text) {
  RouteName name{};
  std::strncpy(name.data(), text, name.size() - 1);
  return name;
}

/// \brief Control thread → command loop: a mode change asked for (divsctl, button, autostart).
struct ModeRequest {
  enum class Kind : std::uint8_t {
    kStartTeach,
    kStopTeach,
    kStartReplay,
    kStopReplay,
    kPause,
    kResume,
    kRecover,
    kShutdown,  ///< SIGTERM: stop the robot, end a teach as interrupted, then idle
  };
  std::uint64_t id = 0;
  /// kStartReplay with has_start_heading: the start check's heading offset (+ = turned left of
  /// the route's start heading), radians, for the drift filter (nav::DrivingStage::start()).
  double start_heading_rad = 0.0;
  Kind kind = Kind::kStopReplay;
  bool has_start_heading = false;  ///< kStartReplay: the start check measured the heading
  int route_slot = -1;             ///< kStartReplay: the loaded route
  RouteName name{};                ///< kStartTeach: the new route's name
};

/// \brief Command loop → control thread: the answer to one ModeRequest.
struct ModeReply {
  std::uint64_t id = 0;
  bool ok = false;
  msg::Mode mode = msg::Mode::kIdle;  ///< the mode after the request
  const char* reason = nullptr;       ///< static sentence when refused
};

/// \brief Command loop → estimation thread.
struct EstimationCommand {
  enum class Kind : std::uint8_t {
    kStartTeach,
    kStopTeach,
    kStartReplay,
    kStopReplay,
  };
  Kind kind = Kind::kStopReplay;
  int route_slot = -1;
  msg::Odometry origin;
  RouteName name{};
  bool complete = true;  ///< kStopTeach: false when the teach was interrupted (fault, SIGTERM)
};

/// \brief Estimation thread → command loop.
struct EstimationOutput {
  enum class Kind : std::uint8_t {
    kEstimate,       ///< a frame went through the estimation stage
    kReplayStarted,  ///< the estimation stage started the replay
    kReplayRefused,  ///< it refused (reason)
  };
  Kind kind = Kind::kEstimate;
  msg::DriftEstimate estimate;
  /// kEstimate: when the capture thread received the frame, CLOCK_MONOTONIC (wall time, also
  /// with a simulated clock: the capture-to-command latency is the daemon's own work).
  std::int64_t received_wall_ns = 0;
  /// kEstimate: the estimation stage's work on the frame, wall time (part of the latency above).
  std::int64_t estimation_wall_ns = 0;
  bool ground_steers = false;    ///< kReplayStarted
  const char* reason = nullptr;  ///< kReplayRefused
};

/// \brief CAN receive thread → command loop: the link to the firmware as last heard.
struct LinkState {
  msg::Odometry odometry;              ///< latest encoder-derived odometry
  std::uint64_t odometry_samples = 0;  ///< samples since the start (< 2: no odometry yet)
  std::int64_t last_heartbeat_ns = 0;  ///< receive time of the last heartbeat (0: never)
  std::int64_t last_encoder_ns = 0;    ///< receive time of the last encoder sample
  std::int64_t bus_off_since_ns = 0;   ///< bus-off since (0: not bus-off)
  std::uint8_t firmware_state = 0;     ///< divsnav_can_state of the last heartbeat
  std::uint32_t firmware_error_bits = 0;
};

/// \brief Command loop → control thread: something to log and act on.
struct DaemonEvent {
  enum class Kind : std::uint8_t {
    kModeChange,
    kFaultRaised,
    kFaultCleared,
    kRouteEnd,       ///< the replay reached the route's end
    kZeroCommanded,  ///< the first zero set-point after a fault's onset went out
    kWarning,        ///< reason: a static sentence (e.g. a CAN write failed)
  };
  Kind kind = Kind::kWarning;
  std::int64_t timestamp_ns = 0;
  msg::Mode from = msg::Mode::kIdle;
  msg::Mode to = msg::Mode::kIdle;
  msg::FaultKind fault = msg::FaultKind::kCameraStale;
  double value = 0.0;  ///< kZeroCommanded: ms from the onset; kRouteEnd: progress, m
  const char* reason = nullptr;
};

/// \brief One fault as status shows it.
struct FaultStatus {
  bool active = false;
  std::int64_t since_ns = 0;
  const char* reason = nullptr;
};

/// \brief Command loop → control thread: everything `divsctl status` shows, published every tick.
struct StatusSnapshot {
  std::int64_t timestamp_ns = 0;
  std::uint64_t ticks = 0;
  msg::Mode mode = msg::Mode::kIdle;
  int route_slot = -1;  ///< the replayed route (replaying, paused, fault after a replay)
  bool teaching = false;
  bool replay_interrupted = false;  ///< a replay waits for resume (paused, or fault → recover)
  double progress_m = 0.0;
  double route_length_m = 0.0;
  bool have_estimate = false;
  msg::DriftEstimate estimate;
  std::array<FaultStatus, 5> faults{};
  bool have_last_fault = false;
  msg::FaultKind last_fault_kind = msg::FaultKind::kCameraStale;
  const char* last_fault_reason = nullptr;
  double last_fault_zero_after_ms = -1.0;  ///< −1: no zero set-point out yet
  double rate_hz = 0.0;
  double period_jitter_p50_us = 0.0;
  double period_jitter_p99_us = 0.0;
  double period_jitter_max_us = 0.0;
  std::uint64_t overruns = 0;
  double capture_to_command_p50_us = 0.0;
  double capture_to_command_p99_us = 0.0;
  double capture_to_command_max_us = 0.0;
  std::uint64_t capture_to_command_count = 0;
  double estimation_p50_us = 0.0;  ///< the estimation stage's work per estimated frame
  double estimation_p99_us = 0.0;
  double estimation_max_us = 0.0;
  std::uint64_t setpoints_sent = 0;
  std::uint64_t setpoint_write_failures = 0;
  msg::Twist last_command;
};

}  // namespace divsnav::daemon
