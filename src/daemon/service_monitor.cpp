#include "service_monitor.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <sstream>

#include "divsnav/common/clock.h"
#include "divsnav/common/thread_start.h"
#include "realtime.h"

namespace divsnav::daemon {

namespace {

constexpr std::int64_t kStatusPeriodNs = 250'000'000;
// The control thread may wait this long for a log dump (Supervisor::dumpLog, SIGUSR1: 120 s)
// or a route save; only a longer stand-still is a stuck control thread.
constexpr std::int64_t kControlStallNs = 150'000'000'000;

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
  if (notifier_.watchdogTimeoutNs() <= 0) {
    return;
  }
  watchdog_.start(notifier_.watchdogTimeoutNs() / 4, now_ns);
  spdlog::info("watchdog: {:.1f} s; pinged while every loop makes progress",
               static_cast<double>(notifier_.watchdogTimeoutNs()) * 1e-9);
  thread_ = common::startThread([] { nameThread("divsd-watchdog"); }, [this] { runWatchdog(); });
}

ServiceMonitor::~ServiceMonitor() {
  stopWatchdog();
}

void ServiceMonitor::stopWatchdog() {
  watchdog_stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) {
    thread_.join();
  }
}

void ServiceMonitor::runWatchdog() {
  std::uint64_t control_seen = control_heartbeat_.load(std::memory_order_relaxed);
  std::int64_t control_turned_ns = common::monotonicNowNs();
  bool stall_logged = false;
  while (!watchdog_stop_.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::int64_t now_ns = common::monotonicNowNs();
    const std::uint64_t control = control_heartbeat_.load(std::memory_order_relaxed);
    if (control != control_seen) {
      control_seen = control;
      control_turned_ns = now_ns;
    }
    const bool control_alive = now_ns - control_turned_ns < kControlStallNs;
    if (control_alive && watchdog_.poll(now_ns)) {
      notifier_.watchdogPing();
      stall_logged = false;
      continue;
    }
    if (stall_logged) {
      continue;
    }
    if (!control_alive) {
      stall_logged = true;
      spdlog::error(
          "watchdog: the control thread has not turned for {:.0f} s: systemd restarts "
          "divsd",
          static_cast<double>(now_ns - control_turned_ns) * 1e-9);
    } else if (watchdog_.sinceLastPingNs(now_ns) > notifier_.watchdogTimeoutNs() / 2) {
      stall_logged = true;
      spdlog::error(
          "watchdog: no progress of the {} loop for {:.1f} s: systemd restarts divsd "
          "if it stays stuck",
          watchdog_.stalledLoops(), static_cast<double>(watchdog_.sinceLastPingNs(now_ns)) * 1e-9);
    }
  }
}

bool ServiceMonitor::devicesTried() const {
  const auto tried = [](const DeviceHealth& h) {
    return h.up.load(std::memory_order_acquire) || h.failures.load(std::memory_order_relaxed) > 0;
  };
  return tried(devices_.camera) && (!has_button_ || tried(devices_.button));
}

void ServiceMonitor::poll(const Supervisor& supervisor, std::int64_t now_ns) {
  control_heartbeat_.fetch_add(1, std::memory_order_relaxed);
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
  stopWatchdog();
  notifier_.stopping();
}

}  // namespace divsnav::daemon
