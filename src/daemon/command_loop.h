#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "daemon_channels.h"
#include "divsnav/core/params.h"
#include "divsnav/daemon/fault_monitor.h"
#include "divsnav/daemon/latency_histogram.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "divsnav/log/flight_record.h"
#include "divsnav/nav/driving_stage.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/route.h"

namespace divsnav::daemon {

/// \brief Settings of the command loop.
struct CommandLoopConfig {
  std::int64_t period_ns = 20'000'000;  ///< fixed rate, 50 Hz
  FaultLimits limits;
  bool auto_recover = true;  ///< leave `fault` by itself once every device fault has cleared
  core::DivsParams divs;
  nav::NavParams nav;
  /// TEST ONLY (divsd --test-freeze-command-loop-after S): after this long the loop stops
  /// turning, as if stuck in a step, until the daemon stops; 0: never. The systemd boot test
  /// uses it to see the service watchdog restart divsd.
  std::int64_t test_freeze_after_ns = 0;
};

/// \brief The daemon's real-time heart and its mode authority: the fixed-rate motor command
/// loop with the safety and driving stages (DESIGN.md §3).
///
/// Every period it reads the link (odometry, heartbeat, bus-off) and the camera's last frame
/// time, runs the FaultMonitor, applies the mode requests of the control thread and the drift
/// estimates of the estimation thread, computes the command (the driving stage's while
/// replaying, zero otherwise) and sends it — always, except while teaching, when another
/// commander (the operator's joystick) drives and the daemon only listens. A fault in any mode
/// makes the command zero at once (the same tick) and enters `fault`; the time from the fault's
/// onset to the first zero set-point is recorded with it. After `paused` or `fault` the robot
/// moves again only on a fresh request (resume), never by itself.
///
/// Between periods it sleeps on its doorbell to the next absolute deadline (Doorbell::waitUntil:
/// clock_nanosleep(TIMER_ABSTIME) semantics on CLOCK_MONOTONIC, no drift); a new drift estimate
/// rings it, and the command that reflects the estimate goes out at once — that is the
/// capture-to-command latency — without moving the period's deadlines.
///
/// Modes: idle →teach start→ teaching →teach stop→ idle; idle →replay start (estimation stage
/// accepted the route)→ replaying ⇄ paused; replaying →route end→ idle; any →fault→ fault
/// →recover (or auto, when configured and the devices are back)→ paused (an interrupted replay)
/// or idle.
///
/// configure() allocates; run() is real-time safe (no allocation, lock, log or I/O but the CAN
/// write and the doorbell's futex). One thread calls run().
class CommandLoop {
 public:
  CommandLoop(Channels& channels, hw::Clock& clock, hw::WheelCommandSender& sender,
              const std::array<const nav::Route*, 2>& routes);
  CommandLoop(const CommandLoop&) = delete;
  CommandLoop& operator=(const CommandLoop&) = delete;
  ~CommandLoop() = default;
  CommandLoop(CommandLoop&&) = delete;
  CommandLoop& operator=(CommandLoop&&) = delete;

  [[nodiscard]] std::optional<std::string> configure(const CommandLoopConfig& config);
  /// \brief Runs until channels.stop, then sends a last zero set-point.
  void run();
  /// \brief Where the flight recorder's records of this thread go (commands, set-points, loop
  /// timing, the CAN frames it sends); nullptr: none. Before run().
  void setFlightLog(log::FlightRecordQueue* queue);

 private:
  void handleRequest(const ModeRequest& request, std::int64_t now_ns);
  void handleEstimation(const EstimationOutput& output, std::int64_t now_ns);
  void reply(const ModeRequest& request, bool ok, const char* reason);
  void setMode(msg::Mode mode, std::int64_t now_ns, const char* reason);
  void stopTeach(bool complete);
  void stopReplay();
  void evaluateFaults(std::int64_t now_ns);
  void sendCommand(std::int64_t now_ns);
  void publishStatus(std::int64_t now_ns);
  void freezeForTest() const;
  void postEvent(const DaemonEvent& event);
  [[nodiscard]] bool odometryValid() const { return link_.odometry_samples >= 2; }

  Channels& channels_;
  hw::Clock& clock_;
  hw::WheelCommandSender& sender_;
  std::array<const nav::Route*, 2> routes_;
  CommandLoopConfig config_;
  nav::DrivingStage driving_;
  FaultMonitor faults_;

  msg::Mode mode_ = msg::Mode::kIdle;
  LinkState link_;
  int route_slot_ = -1;
  bool replay_started_ = false;  // the stages run a replay (replaying, paused, or fault after one)
  bool pending_start_ = false;   // a replay start waits for the estimation stage
  ModeRequest pending_request_;
  msg::Odometry origin_;
  double progress_m_ = 0.0;
  double route_length_m_ = 0.0;
  bool have_estimate_ = false;
  msg::DriftEstimate last_estimate_;
  bool low_confidence_distance_ = false;
  std::int64_t last_usable_estimate_ns_ = 0;
  // Set when an estimate changed the command since the last send: its frame's receive time,
  // CLOCK_MONOTONIC.
  std::int64_t latency_from_ns_ = 0;
  std::int64_t last_estimation_ns_ = 0;  // the estimation time of the estimate it waits for
  std::int64_t wake_late_ns_ = -1;       // this tick's lateness (-1: not a periodic tick)
  log::FlightRecordQueue* log_ = nullptr;

  bool have_last_fault_ = false;
  msg::FaultKind last_fault_kind_ = msg::FaultKind::kCameraStale;
  const char* last_fault_reason_ = nullptr;
  std::int64_t last_fault_onset_ns_ = 0;
  double last_fault_zero_after_ms_ = -1.0;

  msg::VelocityCommand command_;
  std::uint64_t ticks_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t write_failures_ = 0;
  LatencyHistogram jitter_;
  LatencyHistogram capture_to_command_;
  LatencyHistogram estimation_;  // the estimation stage's share of it
  StatusSnapshot status_;
};

}  // namespace divsnav::daemon
