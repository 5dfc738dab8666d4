#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "daemon_channels.h"
#include "progress_watchdog.h"
#include "supervisor.h"
#include "systemd_notifier.h"

namespace divsnav::daemon {

/// \brief divsd as a systemd service (Type=notify, WatchdogSec=): the control thread's
/// notifications.
///
/// - READY=1 once the devices have been opened (the CAN bus at start; the camera and the button
///   by their threads: up, or tried and failed — a camera plugged in later is a fault that
///   clears, not a start-up that never ends) and the command loop's first set-point went out.
/// - STATUS= with the mode, the route and the active faults, whenever they change.
/// - WATCHDOG=1 only when every loop (capture, CAN receive, estimation, command, recorder) made
///   progress since the last ping (ProgressWatchdog), at most every quarter of WatchdogSec; a
///   loop stuck for half of it is logged by name. The ping comes from a thread of its own
///   (divsd-watchdog, not real-time), so the control thread may block in a long request (a log
///   dump waits up to 120 s for the log thread) without getting divsd killed; a control thread
///   that has not turned for 150 s stops the pings too.
/// - STOPPING=1 when the daemon begins to shut down.
///
/// Without systemd every notification is a no-op (and no thread starts). begin(), poll() and
/// stopping() belong to the control thread; not real-time safe.
class ServiceMonitor {
 public:
  ServiceMonitor(Channels& channels, const DeviceHealthSet& devices,
                 const std::atomic<std::uint64_t>& recorder_heartbeat, bool has_button);
  ~ServiceMonitor();
  ServiceMonitor(const ServiceMonitor&) = delete;
  ServiceMonitor& operator=(const ServiceMonitor&) = delete;
  ServiceMonitor(ServiceMonitor&&) = delete;
  ServiceMonitor& operator=(ServiceMonitor&&) = delete;

  /// \brief Reads systemd's environment and, with WatchdogSec=, arms the watchdog and starts its
  /// thread (after the loops' threads started).
  void begin(std::int64_t now_ns);
  /// \brief Readiness, status and the watchdog's ping. Every control-loop turn.
  void poll(const Supervisor& supervisor, std::int64_t now_ns);
  /// \brief Ends the pings (joins the watchdog thread), then STOPPING=1.
  void stopping();

 private:
  [[nodiscard]] bool devicesTried() const;
  void runWatchdog();
  void stopWatchdog();

  Channels& channels_;
  const DeviceHealthSet& devices_;
  bool has_button_;
  SystemdNotifier notifier_;
  ProgressWatchdog watchdog_;
  bool ready_ = false;
  std::atomic<std::uint64_t> control_heartbeat_{0};  ///< poll() turns
  std::atomic<bool> watchdog_stop_{false};
  std::thread thread_;
  std::string status_;
  std::int64_t next_status_ns_ = 0;
};

}  // namespace divsnav::daemon
