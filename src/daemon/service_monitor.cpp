#include "service_monitor.h"

#include <spdlog/spdlog.h>

#include <sstream>

namespace divsnav::daemon {

namespace {

constexpr std::int64_t kStatusPeriodNs = 250'000'000;

/// "replaying route 'corridor'; faults: camera_stale" from `divsctl status --json`'s object.
std::string statusText(const nlohmann::json& s) {
  std::ostringstream text;
  text << s.value("mode", "unknown");
  if (s.contains("route") && s["route"].is_string()) {
    text << " route '" << s["route"].get<std::string>() << "'";
  }
  if (s.contains("faults") && s["faults"].is_array() && !s["faults"].empty()) {
    text << "; faults:";
    for (const nlohmann::json& f : s["faults"]) {
      text << ' ' << f.value("kind", "?");
    }
  }
  return text.str();
}

}  // namespace

ServiceMonitor::ServiceMonitor(Channels& channels, const DeviceHealthSet& devices,
                               const std::atomic<std::uint64_t>& recorder_heartbeat,
                               bool has_button)
    : channels_(channels), devices_(devices), has_button_(has_button) {
  Channels::Heartbeats& h = channels_.heartbeats;
  watchdog_.watch("capture", h.capture);
  watchdog_.watch("CAN receive", h.can_receive);
  watchdog_.watch("estimation", h.estimation);
  watchdog_.watch("command", h.command);
  watchdog_.watch("recorder", recorder_heartbeat);
}

void ServiceMonitor::begin(std::int64_t now_ns) {
  notifier_.init();
  if (notifier_.watchdogTimeoutNs() > 0) {
    watchdog_.start(notifier_.watchdogTimeoutNs() / 4, now_ns);
    spdlog::info("watchdog: {:.1f} s; pinged while every loop makes progress",
                 static_cast<double>(notifier_.watchdogTimeoutNs()) * 1e-9);
  }
}

bool ServiceMonitor::devicesTried() const {
  const auto tried = [](const DeviceHealth& h) {
    return h.up.load(std::memory_order_acquire) || h.failures.load(std::memory_order_relaxed) > 0;
  };
  return tried(devices_.camera) && (!has_button_ || tried(devices_.button));
}

void ServiceMonitor::poll(const Supervisor& supervisor, std::int64_t now_ns) {
  if (notifier_.watchdogTimeoutNs() > 0) {
    if (watchdog_.poll(now_ns)) {
      notifier_.watchdogPing();
      stall_logged_ = false;
    } else if (!stall_logged_ &&
               watchdog_.sinceLastPingNs(now_ns) > notifier_.watchdogTimeoutNs() / 2) {
      stall_logged_ = true;
      spdlog::error(
          "watchdog: no progress of the {} loop for {:.1f} s: systemd restarts divsd "
          "if it stays stuck",
          watchdog_.stalledLoops(), static_cast<double>(watchdog_.sinceLastPingNs(now_ns)) * 1e-9);
    }
  }
  if (!notifier_.notifying() || now_ns < next_status_ns_) {
    return;
  }
  next_status_ns_ = now_ns + kStatusPeriodNs;
  const nlohmann::json s = supervisor.status();
  std::string text = statusText(s);
  if (!ready_) {
    const bool commanded = s["loop"].value("setpoints_sent", std::uint64_t{0}) > 0 ||
                           s["loop"].value("setpoint_write_failures", std::uint64_t{0}) > 0;
    if (!commanded || !devicesTried()) {
      return;
    }
    ready_ = true;
    status_ = text;
    notifier_.ready(text);
    spdlog::info("ready: {}", text);
    return;
  }
  if (text != status_) {
    status_ = text;
    notifier_.status(text);
  }
}

void ServiceMonitor::stopping() {
  notifier_.stopping();
}

}  // namespace divsnav::daemon
