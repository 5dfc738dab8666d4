#pragma once

// divsd's side of systemd's service protocol: readiness, status and stopping notifications,
// the service watchdog's keep-alive ping (sd_notify(3), sd_watchdog_enabled(3)) and the
// control socket passed by socket activation (sd_listen_fds(3)).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace divsnav::daemon {

/// \brief Tells systemd about the service (Type=notify): READY=1, STATUS=…, STOPPING=1 and the
/// watchdog's WATCHDOG=1.
///
/// Every call is a no-op when divsd was not started by systemd (no $NOTIFY_SOCKET): the daemon
/// runs the same from a shell. The constructor does no I/O; init() reads the environment once.
/// Not real-time safe (a datagram per call): the control thread calls it. Copying is disabled.
class SystemdNotifier {
 public:
  SystemdNotifier() = default;
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;
  ~SystemdNotifier() = default;
  SystemdNotifier(SystemdNotifier&&) = delete;
  SystemdNotifier& operator=(SystemdNotifier&&) = delete;

  /// \brief Reads $NOTIFY_SOCKET and the watchdog's $WATCHDOG_USEC / $WATCHDOG_PID (left set:
  /// nothing divsd starts reads them). Call once, before the other calls.
  void init();
  /// \brief True when systemd listens ($NOTIFY_SOCKET is set).
  [[nodiscard]] bool notifying() const { return notifying_; }
  /// \brief The watchdog's timeout (WatchdogSec=), ns; 0 when the service has no watchdog.
  [[nodiscard]] std::int64_t watchdogTimeoutNs() const { return watchdog_timeout_ns_; }

  /// \brief READY=1 with STATUS=\a status: start-up is complete.
  void ready(std::string_view status);
  /// \brief STATUS=\a status (`systemctl status` shows it).
  void status(std::string_view status);
  /// \brief STOPPING=1: the service is shutting down.
  void stopping();
  /// \brief WATCHDOG=1: the keep-alive ping.
  void watchdogPing();

 private:
  void send(const std::string& message) const;

  bool notifying_ = false;
  std::int64_t watchdog_timeout_ns_ = 0;
};

/// \brief The control socket passed by systemd's socket activation (divsd.socket): the first
/// and only file descriptor of $LISTEN_FDS when $LISTEN_PID is this process. Unsets both, so
/// nothing divsd starts inherits them.
/// \param[out] fd the descriptor (SD_LISTEN_FDS_START, 3), or -1 when none was passed
/// \return std::nullopt, or why the passed descriptors cannot be divsd's control socket (more
///   than one, or not a listening AF_UNIX stream socket); *fd is then -1 and the descriptors
///   are closed
[[nodiscard]] std::optional<std::string> activatedControlSocket(int* fd);

}  // namespace divsnav::daemon
