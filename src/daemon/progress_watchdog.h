#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace divsnav::daemon {

/// \brief Decides when divsd may ping systemd's service watchdog: only when every watched loop
/// made progress since the last ping.
///
/// Each loop (capture, CAN receive, estimation, command, recorder) bumps its heartbeat counter
/// once per turn with a relaxed increment (real-time safe); every loop turns at least every
/// 100 ms even when idle (its device read, poll or doorbell wait has a timeout), so a counter
/// that stands still means a thread stuck inside a step. The control thread calls poll() every
/// turn of its own loop: it answers "ping now" once every counter has moved since the last
/// ping and at least the minimum interval has passed. A loop stuck for the whole WatchdogSec
/// therefore means no ping, and systemd kills and restarts divsd.
///
/// States: unarmed (constructed) →start()→ armed. watch() before start(). Not real-time safe
/// itself (the control thread's); reading the counters is.
class ProgressWatchdog {
 public:
  /// \brief Watches \a counter, the heartbeat of the loop called \a name (a static string).
  /// Borrowed: it must outlive the watchdog.
  void watch(const char* name, const std::atomic<std::uint64_t>& counter);
  /// \brief Arms the watchdog at \a now_ns: pings at most every \a min_interval_ns.
  void start(std::int64_t min_interval_ns, std::int64_t now_ns);
  /// \return true when a ping is due at \a now_ns (every counter moved since the last one and
  ///   the interval has passed); the current counts become the reference for the next one.
  [[nodiscard]] bool poll(std::int64_t now_ns);
  /// \brief The loops whose counter has not moved since the last ping, comma-separated ("" when
  /// none).
  [[nodiscard]] std::string stalledLoops() const;
  /// \brief Time since the last ping (or start()), ns.
  [[nodiscard]] std::int64_t sinceLastPingNs(std::int64_t now_ns) const {
    return now_ns - last_ping_ns_;
  }

 private:
  struct Loop {
    const char* name;
    const std::atomic<std::uint64_t>* counter;
    std::uint64_t at_last_ping;
  };
  std::vector<Loop> loops_;
  std::int64_t min_interval_ns_ = 0;
  std::int64_t last_ping_ns_ = 0;
  bool armed_ = false;
};

}  // namespace divsnav::daemon
