#include "systemd_notifier.h"

#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace divsnav::daemon {

void SystemdNotifier::init() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  notifying_ = socket != nullptr && *socket != '\0';
  std::uint64_t usec = 0;
  // > 0: the watchdog is on for this process ($WATCHDOG_PID, when set, is ours).
  watchdog_timeout_ns_ =
      sd_watchdog_enabled(0, &usec) > 0 ? static_cast<std::int64_t>(usec) * 1000 : 0;
}

void SystemdNotifier::send(const std::string& message) const {
  if (notifying_) {
    (void)sd_notify(0, message.c_str());
  }
}

void SystemdNotifier::ready(std::string_view status) {
  send("READY=1\nSTATUS=" + std::string(status));
}

void SystemdNotifier::status(std::string_view status) {
  send("STATUS=" + std::string(status));
}

void SystemdNotifier::stopping() {
  send("STOPPING=1\nSTATUS=stopping: the robot stops");
}

void SystemdNotifier::watchdogPing() {
  send("WATCHDOG=1");
}

std::optional<std::string> activatedControlSocket(int* fd) {
  *fd = -1;
  const int n = sd_listen_fds(1);
  if (n == 0) {
    return std::nullopt;
  }
  if (n < 0) {
    return std::string("socket activation: ") + std::strerror(-n);
  }
  if (n > 1) {
    for (int i = 0; i < n; ++i) {
      ::close(SD_LISTEN_FDS_START + i);
    }
    return "socket activation passed " + std::to_string(n) +
           " sockets; divsd takes one (its control socket)";
  }
  if (sd_is_socket_unix(SD_LISTEN_FDS_START, SOCK_STREAM, 1, nullptr, 0) <= 0) {
    ::close(SD_LISTEN_FDS_START);
    return "socket activation passed a descriptor that is not a listening Unix stream socket";
  }
  *fd = SD_LISTEN_FDS_START;
  return std::nullopt;
}

}  // namespace divsnav::daemon
