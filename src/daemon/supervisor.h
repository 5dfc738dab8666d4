#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "daemon_channels.h"
#include "device_threads.h"
#include "divsnav/daemon/control_protocol.h"
#include "divsnav/daemon/control_server.h"
#include "divsnav/daemon/daemon.h"
#include "divsnav/daemon/route_store.h"
#include "divsnav/nav/route.h"
#include "flight_recorder.h"
#include "route_recorder.h"

namespace divsnav::daemon {

/// \brief Health of the daemon's devices, for logs.
struct DeviceHealthSet {
  DeviceHealth camera;
  DeviceHealth can;
  DeviceHealth button;
};

/// \brief The control thread's logic: answers divsctl (ControlHandler), turns button presses
/// and the autostart into mode requests, loads routes for the command loop, logs the command
/// loop's events and tells the simulation when a teach begins and ends. Not real-time: it may
/// allocate, log and do I/O (route files). One thread (the control thread) calls everything.
class Supervisor final : public ControlHandler {
 public:
  Supervisor(DaemonSettings settings, Channels& channels, hw::Clock& clock, RouteStore& store,
             RouteRecorder& recorder, std::array<nav::Route, 2>& slots, DeviceHealthSet& devices,
             SimControl* sim, FlightRecorder* flight = nullptr);

  /// \brief Starts the autostart timer (when configured).
  void begin();
  ControlReply handle(const ControlRequest& request) override;
  /// \brief Events, button presses, autostart. Call often (every control-loop turn).
  void poll();
  /// \brief SIGTERM: stops the robot and ends a teach as interrupted, waiting for its file.
  void shutdown();

  /// \brief The status object of `divsctl status --json`.
  [[nodiscard]] nlohmann::json status() const;

 private:
  // Sends a mode request and waits for the command loop's answer.
  ModeReply ask(ModeRequest::Kind kind, int route_slot = -1, const std::string& name = "",
                std::optional<double> start_heading_rad = std::nullopt);
  ControlReply teachStart(std::string name);
  ControlReply teachStop();
  // \a timeout_s: how long the client waits for the reply (none: no limit); a start that could
  // not be answered within it is refused (the robot never drives off after its client gave up).
  ControlReply replayStart(const std::string& route, bool force = false,
                           std::optional<double> timeout_s = std::nullopt);
  // The start check (nav::StartView): null when the replay of \a loaded (named \a name) may
  // start, with \a result its figures (null: not checked) and \a heading_rad the heading
  // offset it measured, radians (nav::startHeading_rad(); none when not checked; also when a
  // refusal is overridden); else why not (one line). Waits up to start_check.frame_wait for a
  // camera frame taken after the call and, when that view falls short of min_score, for
  // start_check.views − 1 more view_interval apart, whose median it judges instead (control
  // thread only; the command loop keeps the robot at zero meanwhile) — but never past
  // \a answer_by (wall clock): then why not.
  std::optional<std::string> checkStart(const std::string& name, const LoadedRoute& loaded,
                                        bool force, nlohmann::json& result,
                                        std::optional<double>& heading_rad,
                                        std::chrono::steady_clock::time_point answer_by);
  ControlReply simple(ModeRequest::Kind kind);
  [[nodiscard]] ControlReply routesList() const;
  [[nodiscard]] ControlReply routesShow(const std::string& name) const;
  ControlReply routesDelete(const std::string& name);
  ControlReply dumpLog(const ControlRequest& request);
  // The flight recorder's record of a mode change or fault (control thread's queue).
  void logEvent(const DaemonEvent& event);
  // The flight recorder's route record (control thread's queue): what a review pairs a replay
  // with.
  void logRoute(msg::RouteEvent::Kind kind, const std::string& name, std::size_t frames,
                double length_m, bool complete);
  // Logs every teach's end (a stop, a fault, SIGTERM) once the recorder thread reported it.
  void pollTeachOutcome();
  ControlReply sim(const ControlRequest& request);
  void onButton(const hw::ButtonEvent& event);
  void onEvent(const DaemonEvent& event);
  void pollAutostart();
  void logDevices();
  [[nodiscard]] StatusSnapshot snapshot() const;
  [[nodiscard]] double seconds(std::int64_t ns) const;

  DaemonSettings settings_;
  Channels& channels_;
  hw::Clock& clock_;
  RouteStore& store_;
  RouteRecorder& recorder_;
  std::array<nav::Route, 2>& slots_;
  std::array<std::string, 2> slot_names_;
  int next_slot_ = 0;
  std::string teach_name_;
  std::uint64_t logged_teach_outcome_ = 0;  // the recorder's outcome sequence last logged
  DeviceHealthSet& devices_;
  SimControl* sim_;
  FlightRecorder* flight_;
  std::uint64_t next_id_ = 0;
  std::int64_t start_ns_ = 0;
  enum class Autostart : std::uint8_t { kOff, kDelay, kWaitButton, kRetry, kDone };
  Autostart autostart_ = Autostart::kOff;
  std::int64_t autostart_at_ns_ = 0;
  std::int64_t autostart_give_up_ns_ = 0;
  std::array<bool, 3> device_up_{};
};

}  // namespace divsnav::daemon
