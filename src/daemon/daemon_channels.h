#pragma once
// Every handoff between divsd's threads (DESIGN.md §3), in one place: lock-free SPSC rings and
// latest-value slots, and the doorbells their consumers sleep on. Each has exactly one
// producer thread and one consumer thread, named in its comment.

#include <atomic>
#include <cstdint>

#include "daemon_messages.h"
#include "divsnav/hardware/button.h"
#include "divsnav/nav/start_view.h"
#include "divsnav/pipeline/latest_slot.h"
#include "divsnav/pipeline/spsc_ring.h"
#include "doorbell.h"

namespace divsnav::daemon {

/// A camera frame in the pool, as the capture thread filled it.
struct PooledFrame {
  std::uint8_t slot = 0;          ///< index in the frame pool
  std::int64_t timestamp_ns = 0;  ///< capture time (driver)
  std::int64_t received_ns = 0;   ///< when the capture thread got it from the driver
  /// The same moment on CLOCK_MONOTONIC (the latency is wall time also on a simulated clock).
  std::int64_t received_wall_ns = 0;
  std::uint64_t sequence = 0;
};

inline constexpr std::size_t kFramePoolSize = 4;

// Grouped by hand-off, not by size: the padding is the rings' cache-line alignment.
// NOLINTNEXTLINE(clang-analyzer-optin.performance.Padding): see above.
struct Channels {
  // capture → estimation: filled pool slots; estimation → capture: slots to refill.
  pipeline::SpscRing<PooledFrame, kFramePoolSize> frames;
  pipeline::SpscRing<std::uint8_t, kFramePoolSize> free_frames;
  Doorbell estimation_bell;  ///< rung by capture (frame), CAN rx (odometry), command (command)
  /// capture → command loop (and status): receive time of the newest frame, ns (0: none).
  std::atomic<std::int64_t> last_frame_ns{0};
  std::atomic<std::uint64_t> frames_dropped{0};  ///< capture: no free pool slot

  // CAN receive → estimation: every odometry sample (for the capture-time lookup).
  pipeline::SpscRing<msg::Odometry, 256> odometry;
  // CAN receive → estimation: the operator's latest command (another commander, teach).
  pipeline::LatestSlot<msg::VelocityCommand> operator_command;
  // CAN receive → command loop: the link as last heard.
  pipeline::LatestSlot<LinkState> link;

  // control → command loop, and back.
  pipeline::SpscRing<ModeRequest, 16> requests;
  pipeline::SpscRing<ModeReply, 16> replies;
  Doorbell command_bell;  ///< rung by control (request) and estimation (estimate)

  // command loop → estimation.
  pipeline::SpscRing<EstimationCommand, 16> estimation_commands;
  pipeline::LatestSlot<msg::DrivingFeedback> feedback;
  // estimation → command loop.
  pipeline::SpscRing<EstimationOutput, 64> estimates;

  // command loop → control: events to log and act on; the status of every tick.
  pipeline::SpscRing<DaemonEvent, 256> events;
  pipeline::LatestSlot<StatusSnapshot> status;

  // estimation → control: the start view of the newest camera frame while neither teaching nor
  // replaying (timestamp: its receive time, the daemon's clock), which `replay start` compares
  // with the route's start view.
  pipeline::LatestSlot<nav::StartView> current_view;

  // button → control.
  pipeline::SpscRing<hw::ButtonEvent, 16> buttons;

  /// command loop → the LED thread (and anyone else who only needs the mode).
  std::atomic<msg::Mode> mode{msg::Mode::kIdle};

  /// Set by the control thread to end every loop.
  std::atomic<bool> stop{false};

  /// Each loop's heartbeat, bumped (relaxed) once per turn by its own thread and read by the
  /// control thread's service watchdog (ProgressWatchdog): a count that stands still is a
  /// thread stuck inside a step.
  struct Heartbeats {
    std::atomic<std::uint64_t> capture{0};
    std::atomic<std::uint64_t> can_receive{0};
    std::atomic<std::uint64_t> estimation{0};
    std::atomic<std::uint64_t> command{0};
  } heartbeats;
};

}  // namespace divsnav::daemon
