#include "supervisor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <span>
#include <thread>
#include <vector>

#include "divsnav/common/clock.h"
#include "divsnav/core/units.h"

namespace divsnav::daemon {

using msg::Mode;
using nlohmann::json;

namespace {

constexpr std::array<msg::FaultKind, 5> kAllFaults = {
    msg::FaultKind::kCameraStale, msg::FaultKind::kOdometryStale, msg::FaultKind::kHeartbeatLost,
    msg::FaultKind::kBusOff, msg::FaultKind::kLowConfidence};

ControlReply okReplyWith(json result) {
  return {std::move(result)};
}

bool succeeded(const ControlReply& reply) {
  return std::holds_alternative<json>(reply);
}

std::string failure(const ControlReply& reply) {
  const ControlError* e = std::get_if<ControlError>(&reply);
  return e != nullptr ? e->message : std::string();
}

std::string toStr(std::string_view s) {
  return std::string(s);
}

/// "route-20261217-214500" (UTC): a valid, sortable default name for a teach.
std::string defaultRouteName() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  const std::size_t n = std::strftime(buffer, sizeof buffer, "route-%Y%m%d-%H%M%S", &tm);
  return {buffer, n};
}

json routeJson(const RouteInfo& r) {
  return json{{"name", r.name},
              {"length_m", r.length_m},
              {"frames", r.frames},
              {"created", r.created_iso},
              {"complete", r.complete}};
}

}  // namespace

Supervisor::Supervisor(DaemonSettings settings, Channels& channels, hw::Clock& clock,
                       RouteStore& store, RouteRecorder& recorder, std::array<nav::Route, 2>& slots,
                       DeviceHealthSet& devices, SimControl* sim, FlightRecorder* flight)
    : settings_(std::move(settings)),
      channels_(channels),
      clock_(clock),
      store_(store),
      recorder_(recorder),
      slots_(slots),
      devices_(devices),
      sim_(sim),
      flight_(flight) {}

double Supervisor::seconds(std::int64_t ns) const {
  return core::nsToS(ns - start_ns_);
}

void Supervisor::begin() {
  start_ns_ = clock_.nowNs();
  logged_teach_outcome_ = recorder_.outcome().sequence;
  if (settings_.autostart.enabled) {
    autostart_ = Autostart::kDelay;
    autostart_at_ns_ = start_ns_ + static_cast<std::int64_t>(settings_.autostart.delay_s * 1e9);
    spdlog::info("autostart: replaying route '{}' in {:.1f} s{}", settings_.autostart.route,
                 settings_.autostart.delay_s,
                 settings_.autostart.wait_for_button ? ", after a button press" : "");
  }
}

StatusSnapshot Supervisor::snapshot() const {
  StatusSnapshot s;
  (void)channels_.status.read(s);
  return s;
}

ModeReply Supervisor::ask(ModeRequest::Kind kind, int route_slot, const std::string& name,
                          std::optional<double> start_heading_rad) {
  ModeRequest r;
  r.id = ++next_id_;
  r.kind = kind;
  r.route_slot = route_slot;
  r.has_start_heading = start_heading_rad.has_value();
  r.start_heading_rad = start_heading_rad.value_or(0.0);
  r.name = makeRouteName(name.c_str());
  ModeReply reply;
  reply.reason = "the command loop did not answer";
  if (!channels_.requests.tryPush(r)) {
    reply.reason = "the command loop is busy";
    return reply;
  }
  channels_.command_bell.ring();
  // The command loop answers within a period; a replay start waits for the estimation stage.
  for (int i = 0; i < 2000; ++i) {
    ModeReply got;
    while (channels_.replies.tryPop(got)) {
      if (got.id == r.id) {
        return got;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return reply;
}

ControlReply Supervisor::teachStart(std::string name) {
  if (name.empty()) {
    name = defaultRouteName();
  }
  if (const std::optional<std::string> e = routeNameError(name)) {
    return refused(*e);
  }
  if (store_.exists(name)) {
    return refused("a route named '" + name + "' exists; delete it first or choose another name");
  }
  const ModeReply reply = ask(ModeRequest::Kind::kStartTeach, -1, name);
  if (!reply.ok) {
    return refused(std::string("cannot teach: ") + reply.reason);
  }
  teach_name_ = name;
  logRoute(msg::RouteEvent::Kind::kTeachStarted, name, 0, 0.0, false);
  spdlog::info("teaching route '{}'", name);
  return okReplyWith(json{{"route", name}, {"mode", toStr(msg::toString(reply.mode))}});
}

ControlReply Supervisor::teachStop() {
  const std::uint64_t before = recorder_.outcome().sequence;
  const ModeReply reply = ask(ModeRequest::Kind::kStopTeach);
  if (!reply.ok) {
    return refused(std::string("cannot stop teaching: ") + reply.reason);
  }
  // Wait until the recorder has written the route (its last checkpoint is the whole route):
  // every teach's end gives an outcome, and a save takes milliseconds (250 ms at 1 km).
  TeachOutcome o;
  for (int i = 0; i < 3'000; ++i) {
    o = recorder_.outcome();
    if (o.sequence != before) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (o.sequence == before) {
    return refused("the route '" + teach_name_ + "' was not written in time (see the log)");
  }
  if (!o.saved) {
    return refused("the route '" + o.name + "' could not be saved: " + o.error);
  }
  spdlog::info("route '{}' saved: {:.2f} m, {} frames", o.name, o.length_m, o.frames);
  return okReplyWith(json{
      {"route", o.name}, {"length_m", o.length_m}, {"frames", o.frames}, {"complete", o.complete}});
}

namespace {

using WallClock = std::chrono::steady_clock;

// Why a replay start is refused when its client stops waiting before it could be answered.
std::string clientGaveUp(double timeout_s) {
  return fmt::format(
      "the start could not be answered within the {:.1f} s the request waits (divsctl "
      "--timeout), so it is not made",
      timeout_s);
}

}  // namespace

std::optional<std::string> Supervisor::checkStart(const std::string& name,
                                                  const LoadedRoute& loaded, bool force,
                                                  json& result, std::optional<double>& heading_rad,
                                                  WallClock::time_point answer_by) {
  result = nullptr;
  heading_rad.reset();
  const nav::StartCheckParams& params = settings_.start_check;
  if (!params.enabled) {
    return std::nullopt;
  }
  if (!loaded.meta.start_view.valid()) {
    spdlog::warn(
        "start check: route '{}' has no start view (taught by a divsd from before it kept one): "
        "its start is not checked",
        name);
    return std::nullopt;
  }
  // The camera's view once one taken at or after \a after_ns is there (true), or false past
  // \a until_ns (the daemon's clock) or answer_by (the wall clock the client waits by).
  bool out_of_time = false;
  const auto viewFrom = [&](std::int64_t after_ns, std::int64_t until_ns, nav::StartView& out) {
    for (;;) {
      if (channels_.current_view.read(out) != 0 && out.valid() && out.timestamp_ns >= after_ns) {
        return true;
      }
      if (WallClock::now() > answer_by) {
        out_of_time = true;
        return false;
      }
      if (clock_.nowNs() > until_ns) {
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  };
  // A frame taken after this request: not one from before a `sim place` or a push.
  const std::int64_t asked_ns = clock_.nowNs();
  const auto frame_wait_ns = static_cast<std::int64_t>(params.frame_wait_s * 1e9);
  nav::StartView current;
  if (!viewFrom(asked_ns, asked_ns + frame_wait_ns, current)) {
    if (out_of_time) {
      return std::string("cannot check the start in time");
    }
    return fmt::format("cannot check the start: no camera frame in {:.1f} s", params.frame_wait_s);
  }
  nav::StartMatch match = nav::matchStartView(loaded.meta.start_view, current, params.search_deg);
  int views = 1;
  if (nav::startCheckWantsMoreViews(match, params)) {
    // More views while the robot stands (the command loop keeps it at zero), each a later
    // frame at least view_interval after the one before, and their per-pixel median against
    // the start view: a person walking through the first view is not a reason to refuse.
    std::vector<nav::StartView> seen(static_cast<std::size_t>(params.views));
    seen[0] = current;
    std::size_t taken = 1;
    const std::int64_t step_ns =
        std::max<std::int64_t>(1, static_cast<std::int64_t>(params.view_interval_s * 1e9));
    const std::int64_t views_until_ns =
        clock_.nowNs() + step_ns * static_cast<std::int64_t>(seen.size() - 1) + frame_wait_ns;
    while (taken < seen.size() &&
           viewFrom(seen[taken - 1].timestamp_ns + step_ns, views_until_ns, seen[taken])) {
      ++taken;
    }
    if (out_of_time) {
      return std::string("cannot check the start in time");
    }
    taken -= taken % 2 == 0 ? 1 : 0;  // the median of an odd number of views
    nav::StartView median;
    if (taken > 1 &&
        nav::medianStartView(std::span<const nav::StartView>(seen.data(), taken), median)) {
      match = nav::matchStartView(loaded.meta.start_view, median, params.search_deg);
      views = static_cast<int>(taken);
    }
  }
  if (match.valid) {
    result = json{{"score", match.score},
                  {"heading_offset_deg", match.heading_offset_deg},
                  {"min_score", params.min_score},
                  {"max_heading_deg", params.max_heading_deg},
                  {"views", views},
                  {"forced", force}};
  }
  // The heading the views measured, for the drift filter (nav::startHeading_rad()): also when a
  // low score is overridden, as long as it reaches heading_min_score.
  heading_rad = nav::startHeading_rad(match, params);
  std::optional<std::string> why = nav::startRefusal(match, params);
  if (why && force) {
    spdlog::warn("start check of route '{}' overridden (--force): {}", name, *why);
    return std::nullopt;
  }
  if (why) {
    spdlog::warn("start check of route '{}': {}", name, *why);
    return why;
  }
  spdlog::info(
      "start check of route '{}': the view matches {:.2f} (needs {:.2f}; {} view{}), heading "
      "{:+.1f} deg",
      name, match.score, params.min_score, views, views == 1 ? "" : "s", match.heading_offset_deg);
  return std::nullopt;
}

ControlReply Supervisor::replayStart(const std::string& route, bool force,
                                     std::optional<double> timeout_s) {
  // The reply must be on its way before the client stops waiting: a margin for sending it.
  const WallClock::time_point answer_by =
      timeout_s ? WallClock::now() +
                      std::chrono::duration_cast<WallClock::duration>(std::chrono::duration<double>(
                          *timeout_s - std::min(0.2, 0.5 * *timeout_s)))
                : WallClock::time_point::max();
  const StatusSnapshot s = snapshot();
  if (s.mode != Mode::kIdle) {
    return refused(std::string("cannot replay: the daemon is ") + toStr(msg::toString(s.mode)));
  }
  std::string name = route.empty() ? "latest" : route;
  if (name == "latest") {
    // The newest loadable route, complete or not (as RouteStore::load("latest") picks it).
    std::int64_t newest = -1;
    for (const RouteInfo& r : store_.list()) {
      if (r.created_unix_ns > newest) {
        newest = r.created_unix_ns;
        name = r.name;
      }
    }
    if (newest < 0) {
      return refused("cannot replay: no route has been taught yet");
    }
  }
  std::string error;
  std::optional<LoadedRoute> loaded = store_.load(name, &error);
  if (!loaded) {
    return refused("cannot replay: " + error);
  }
  nav::RouteParams current;
  current.divs = settings_.divs;
  current.ground = settings_.nav.ground;
  current.width = settings_.frame_width;
  current.height = settings_.frame_height;
  if (const char* why = nav::incompatibility(loaded->route.params(), current)) {
    return refused("cannot replay '" + name + "': " + why);
  }
  json start_check;
  std::optional<double> start_heading_rad;
  std::optional<std::string> why =
      checkStart(name, *loaded, force, start_check, start_heading_rad, answer_by);
  // Past the client's wait (during the check or after it) that is the reason, whatever the
  // check said.
  if (timeout_s && WallClock::now() > answer_by) {
    why = clientGaveUp(*timeout_s);
    spdlog::warn("replay of route '{}' not started: {}", name, *why);
  }
  if (why) {
    return refused("cannot replay '" + name + "': " + *why);
  }
  // Alternate the two slots: the one the last replay used may still be read by the
  // estimation thread until it has taken the stop; the other is free.
  const int slot = next_slot_;
  next_slot_ = 1 - next_slot_;
  slots_[static_cast<std::size_t>(slot)] = std::move(loaded->route);
  slot_names_[static_cast<std::size_t>(slot)] = name;
  const ModeReply reply = ask(ModeRequest::Kind::kStartReplay, slot, "", start_heading_rad);
  if (!reply.ok) {
    return refused(std::string("cannot replay '") + name + "': " + reply.reason);
  }
  const nav::Route& replayed = slots_[static_cast<std::size_t>(slot)];
  logRoute(msg::RouteEvent::Kind::kReplayStarted, name, replayed.profileSize(), replayed.length_m(),
           loaded->meta.complete);
  spdlog::info("replaying route '{}' ({:.2f} m)", name, replayed.length_m());
  return okReplyWith(json{{"route", name},
                          {"route_length_m", slots_[static_cast<std::size_t>(slot)].length_m()},
                          {"start_check", start_check}});
}

ControlReply Supervisor::simple(ModeRequest::Kind kind) {
  const ModeReply reply = ask(kind);
  if (!reply.ok) {
    return refused(reply.reason);
  }
  return okReplyWith(json{{"mode", toStr(msg::toString(reply.mode))}});
}

ControlReply Supervisor::routesList() const {
  std::vector<std::string> problems;
  json list = json::array();
  for (const RouteInfo& r : store_.list(&problems)) {
    list.push_back(routeJson(r));
  }
  for (const std::string& p : problems) {
    spdlog::warn("route store: {}", p);
  }
  return okReplyWith(list);
}

ControlReply Supervisor::routesShow(const std::string& name) const {
  std::string error;
  std::optional<RouteInfo> info = store_.info(name, &error);
  std::optional<LoadedRoute> loaded = info ? store_.load(name, &error) : std::nullopt;
  if (!loaded) {
    return refused(error);
  }
  const nav::Route& route = loaded->route;
  json j = routeJson(*info);
  j["vectors"] = route.vectorCount();
  j["bytes_per_frame"] = route.bytesPerFrame();
  j["start_view"] = loaded->meta.start_view.valid();  // false: its start is not checked
  j["camera"] = json{{"width", route.params().width},
                     {"height", route.params().height},
                     {"hfov_deg", loaded->meta.camera_hfov_deg}};
  j["divs"] = json{{"w", route.params().divs.window_frames},
                   {"d", route.params().divs.bins},
                   {"e", route.params().divs.correlation_window},
                   {"q", route.params().divs.selection_distance_m}};
  return okReplyWith(j);
}

ControlReply Supervisor::routesDelete(const std::string& name) {
  const StatusSnapshot s = snapshot();
  if ((s.mode == Mode::kReplaying || s.mode == Mode::kPaused || s.replay_interrupted) &&
      s.route_slot >= 0 && slot_names_[static_cast<std::size_t>(s.route_slot)] == name) {
    return refused("route '" + name + "' is being replayed");
  }
  if (s.mode == Mode::kTeaching && teach_name_ == name) {
    return refused("route '" + name + "' is being taught");
  }
  std::string error;
  if (!store_.remove(name, &error)) {
    return refused(error);
  }
  spdlog::info("route '{}' deleted", name);
  return okReplyWith(json{{"deleted", name}});
}

ControlReply Supervisor::dumpLog(const ControlRequest& request) {
  if (flight_ == nullptr) {
    return refused("this divsd has no flight recorder");
  }
  const json& args = request.args;
  const std::string out = args.contains("out") && args.at("out").is_string()
                              ? args.at("out").get<std::string>()
                              : std::string();
  if (out.empty() || !std::filesystem::path(out).is_absolute()) {
    return refused("dump-log needs an absolute output path");
  }
  std::uint64_t since_ns = 0;
  if (args.contains("since_s")) {
    const double since_s = args.at("since_s").is_number() ? args.at("since_s").get<double>() : -1;
    if (!(since_s >= 0.0)) {
      return refused("since_s must be a number >= 0");
    }
    const double from_ns = static_cast<double>(clock_.nowNs()) - since_s * 1e9;
    since_ns = from_ns > 0.0 ? static_cast<std::uint64_t>(from_ns) : 0;
  }
  const LogDumpResult r = flight_->dump(out, since_ns, 120'000);
  if (!r.ok) {
    return refused(r.error);
  }
  spdlog::info("flight log dumped to {} ({} segments)", out, r.segments);
  return okReplyWith(json{{"out", out}, {"segments", r.segments}});
}

void Supervisor::logEvent(const DaemonEvent& e) {
  if (flight_ == nullptr) {
    return;
  }
  const char* reason = e.reason != nullptr ? e.reason : "";
  if (e.kind == DaemonEvent::Kind::kModeChange) {
    msg::ModeChange m;
    m.timestamp_ns = e.timestamp_ns;
    m.from = e.from;
    m.to = e.to;
    std::strncpy(m.reason, reason, sizeof m.reason - 1);
    (void)flight_->controlQueue().push(m);
  } else if (e.kind == DaemonEvent::Kind::kFaultRaised ||
             e.kind == DaemonEvent::Kind::kFaultCleared) {
    msg::Fault f;
    f.timestamp_ns = e.timestamp_ns;
    f.kind = e.fault;
    f.active = e.kind == DaemonEvent::Kind::kFaultRaised;
    std::strncpy(f.reason, reason, sizeof f.reason - 1);
    (void)flight_->controlQueue().push(f);
  }
}

void Supervisor::logRoute(msg::RouteEvent::Kind kind, const std::string& name, std::size_t frames,
                          double length_m, bool complete) {
  if (flight_ == nullptr) {
    return;
  }
  msg::RouteEvent r;
  r.timestamp_ns = clock_.nowNs();
  r.kind = kind;
  r.complete = complete;
  std::strncpy(r.route, name.c_str(), sizeof r.route - 1);
  r.frames = frames;
  r.length_m = length_m;
  (void)flight_->controlQueue().push(r);
}

void Supervisor::pollTeachOutcome() {
  if (flight_ == nullptr) {
    return;
  }
  const TeachOutcome o = recorder_.outcome();
  if (o.sequence == logged_teach_outcome_) {
    return;
  }
  logged_teach_outcome_ = o.sequence;
  logRoute(o.saved ? msg::RouteEvent::Kind::kTeachSaved : msg::RouteEvent::Kind::kTeachFailed,
           o.name, o.frames, o.length_m, o.complete);
}

ControlReply Supervisor::sim(const ControlRequest& request) {
  if (sim_ == nullptr) {
    return refused("only with divsd --sim");
  }
  std::optional<std::string> error;
  const json& args = request.args;
  switch (request.cmd) {
    case Command::kSimButton:
      error = sim_->pressButton(args.at("press").get<std::string>() == "long");
      break;
    case Command::kSimFault:
      error = sim_->injectFault(args.at("kind").get<std::string>(), args.at("for_s").get<double>());
      break;
    case Command::kSimPlace: {
      if (snapshot().mode != Mode::kIdle) {
        return refused("place the robot while idle (before a replay)");
      }
      error = sim_->place(args.at("heading_deg").get<double>(), args.at("lateral_m").get<double>());
      break;
    }
    default:
      break;
  }
  if (error) {
    return refused(*error);
  }
  return okReplyWith(json::object());
}

ControlReply Supervisor::handle(const ControlRequest& request) {
  const json& args = request.args;
  auto text = [&args](const char* key) {
    return args.contains(key) && args.at(key).is_string() ? args.at(key).get<std::string>()
                                                          : std::string();
  };
  switch (request.cmd) {
    case Command::kStatus:
      return okReplyWith(status());
    case Command::kTeachStart:
      return teachStart(text("name"));
    case Command::kTeachStop:
      return teachStop();
    case Command::kReplayStart:
      return replayStart(
          text("route"),
          args.contains("force") && args.at("force").is_boolean() && args.at("force").get<bool>(),
          args.contains("timeout_s") && args.at("timeout_s").is_number()
              ? std::optional<double>(args.at("timeout_s").get<double>())
              : std::nullopt);
    case Command::kReplayStop:
      return simple(ModeRequest::Kind::kStopReplay);
    case Command::kPause:
      return simple(ModeRequest::Kind::kPause);
    case Command::kResume:
      return simple(ModeRequest::Kind::kResume);
    case Command::kRecover:
      return simple(ModeRequest::Kind::kRecover);
    case Command::kRoutesList:
      return routesList();
    case Command::kRoutesShow:
      return routesShow(text("name"));
    case Command::kRoutesDelete:
      return routesDelete(text("name"));
    case Command::kDumpLog:
      return dumpLog(request);
    case Command::kSimButton:
    case Command::kSimFault:
    case Command::kSimPlace:
      return sim(request);
  }
  return refused("unknown command");
}

json Supervisor::status() const {
  const StatusSnapshot s = snapshot();
  json j;
  j["mode"] = toStr(msg::toString(s.mode));
  if (s.mode == Mode::kTeaching) {
    j["route"] = teach_name_;
  } else if (s.route_slot >= 0) {
    j["route"] = slot_names_[static_cast<std::size_t>(s.route_slot)];
  } else {
    j["route"] = nullptr;
  }
  j["progress_m"] = s.progress_m;
  j["route_length_m"] = s.route_length_m;
  if (s.have_estimate && (s.mode == Mode::kReplaying || s.mode == Mode::kPaused)) {
    j["estimate"] = json{{"shift_columns", s.estimate.shift_columns},
                         {"confidence", s.estimate.confidence},
                         {"delta_theta_deg", s.estimate.delta_theta_deg},
                         {"delta_y_m", s.estimate.delta_y_m},
                         {"teach_index", s.estimate.teach_index}};
  } else {
    j["estimate"] = nullptr;
  }
  json faults = json::array();
  for (const msg::FaultKind kind : kAllFaults) {
    const FaultStatus& f = s.faults[static_cast<std::size_t>(kind)];
    if (f.active) {
      faults.push_back(json{{"kind", toStr(msg::toString(kind))},
                            {"since_s", seconds(f.since_ns)},
                            {"for_s", core::nsToS(s.timestamp_ns - f.since_ns)},
                            {"reason", f.reason != nullptr ? f.reason : ""}});
    }
  }
  j["faults"] = faults;
  if (s.have_last_fault) {
    json last{{"kind", toStr(msg::toString(s.last_fault_kind))},
              {"reason", s.last_fault_reason != nullptr ? s.last_fault_reason : ""}};
    last["zero_command_after_ms"] =
        s.last_fault_zero_after_ms >= 0.0 ? json(s.last_fault_zero_after_ms) : json(nullptr);
    j["last_fault"] = last;
  } else {
    j["last_fault"] = nullptr;
  }
  j["loop"] = json{{"rate_hz", s.rate_hz},
                   {"period_jitter_p50_us", s.period_jitter_p50_us},
                   {"period_jitter_p99_us", s.period_jitter_p99_us},
                   {"period_jitter_max_us", s.period_jitter_max_us},
                   {"overruns", s.overruns},
                   {"capture_to_command_p50_us", s.capture_to_command_p50_us},
                   {"capture_to_command_p99_us", s.capture_to_command_p99_us},
                   {"capture_to_command_max_us", s.capture_to_command_max_us},
                   {"capture_to_command_count", s.capture_to_command_count},
                   {"estimation_p50_us", s.estimation_p50_us},
                   {"estimation_p99_us", s.estimation_p99_us},
                   {"estimation_max_us", s.estimation_max_us},
                   {"setpoints_sent", s.setpoints_sent},
                   {"setpoint_write_failures", s.setpoint_write_failures}};
  j["frames_dropped"] = channels_.frames_dropped.load();
  if (flight_ != nullptr && flight_->enabled()) {
    const log::FlightLogStatus f = flight_->status();
    j["log"] = json{{"writing", f.writing},
                    {"error", f.error.empty() ? json(nullptr) : json(f.error)},
                    {"segments", f.segments},
                    {"bytes", f.bytes},
                    {"messages", f.messages},
                    {"lost_records", f.lost_records},
                    {"dropped_records", flight_->dropped()}};
  } else {
    j["log"] = nullptr;
  }
  if (sim_ != nullptr) {
    const SimControl::Truth t = sim_->truth();
    j["sim"] = json{{"lateral_error_m", t.lateral_error_m},
                    {"heading_error_deg", t.heading_error_deg},
                    {"along_track_error_m", t.along_track_error_m},
                    {"operator_done", t.operator_done},
                    {"have_taught_path", t.have_taught_path}};
  }
  return j;
}

void Supervisor::onButton(const hw::ButtonEvent& event) {
  const bool long_press = event.press == hw::ButtonPress::kLong;
  if (autostart_ == Autostart::kWaitButton) {
    autostart_ = Autostart::kRetry;
    autostart_at_ns_ = clock_.nowNs();
    spdlog::info("button: starting the autostart replay");
    return;
  }
  const Mode mode = snapshot().mode;
  ControlReply reply = refused("nothing to do");
  const char* action = "ignored";
  if (long_press && mode == Mode::kIdle) {
    action = "replay the latest route";
    reply = replayStart("latest");
  } else if (!long_press) {
    switch (mode) {
      case Mode::kIdle:
        action = "start teaching";
        reply = teachStart("");
        break;
      case Mode::kTeaching:
        action = "stop teaching";
        reply = teachStop();
        break;
      case Mode::kReplaying:
        action = "pause";
        reply = simple(ModeRequest::Kind::kPause);
        break;
      case Mode::kPaused:
        action = "resume";
        reply = simple(ModeRequest::Kind::kResume);
        break;
      case Mode::kFault:
        action = "recover";
        reply = simple(ModeRequest::Kind::kRecover);
        break;
    }
  }
  if (succeeded(reply)) {
    spdlog::info("button ({} press): {}", long_press ? "long" : "short", action);
  } else {
    spdlog::warn("button ({} press): {}: {}", long_press ? "long" : "short", action,
                 failure(reply));
  }
}

void Supervisor::onEvent(const DaemonEvent& e) {
  logEvent(e);
  switch (e.kind) {
    case DaemonEvent::Kind::kModeChange:
      spdlog::info("mode {} -> {}: {}", msg::toString(e.from), msg::toString(e.to),
                   e.reason != nullptr ? e.reason : "");
      if (sim_ != nullptr && (e.from == Mode::kTeaching || e.to == Mode::kTeaching)) {
        sim_->setTeaching(e.to == Mode::kTeaching);
      }
      return;
    case DaemonEvent::Kind::kFaultRaised:
      spdlog::error("fault {}: {}", msg::toString(e.fault), e.reason != nullptr ? e.reason : "");
      return;
    case DaemonEvent::Kind::kFaultCleared:
      spdlog::info("fault {} cleared", msg::toString(e.fault));
      return;
    case DaemonEvent::Kind::kZeroCommanded:
      spdlog::info("fault {}: zero set-point {:.1f} ms after the onset", msg::toString(e.fault),
                   e.value);
      return;
    case DaemonEvent::Kind::kRouteEnd:
      spdlog::info("replay reached the route's end ({:.2f} m)", e.value);
      return;
    case DaemonEvent::Kind::kWarning:
      spdlog::warn("{}", e.reason != nullptr ? e.reason : "");
      return;
  }
}

void Supervisor::pollAutostart() {
  const std::int64_t now = clock_.nowNs();
  switch (autostart_) {
    case Autostart::kOff:
    case Autostart::kDone:
    case Autostart::kWaitButton:
      return;
    case Autostart::kDelay:
      if (now < autostart_at_ns_) {
        return;
      }
      if (settings_.autostart.wait_for_button) {
        autostart_ = Autostart::kWaitButton;
        spdlog::info("autostart: waiting for a button press");
        return;
      }
      autostart_ = Autostart::kRetry;
      autostart_give_up_ns_ = now + 120'000'000'000;
      [[fallthrough]];
    case Autostart::kRetry: {
      if (now < autostart_at_ns_) {
        return;
      }
      if (autostart_give_up_ns_ == 0) {
        autostart_give_up_ns_ = now + 120'000'000'000;
      }
      const ControlReply reply = replayStart(settings_.autostart.route);
      if (succeeded(reply)) {
        autostart_ = Autostart::kDone;
        return;
      }
      // Devices may still be coming up at boot: retry while a fault or missing odometry is the
      // reason, for two minutes; anything else (no such route) ends the autostart.
      const std::string why = failure(reply);
      const bool transient = why.find("fault") != std::string::npos ||
                             why.find("odometry") != std::string::npos ||
                             why.find("no camera frame") != std::string::npos;
      if (!transient || now > autostart_give_up_ns_) {
        spdlog::error("autostart: {}", why);
        autostart_ = Autostart::kDone;
        return;
      }
      autostart_at_ns_ = now + 1'000'000'000;
      return;
    }
  }
}

void Supervisor::logDevices() {
  const std::array<std::pair<const char*, DeviceHealth*>, 3> devices = {
      std::pair{"camera", &devices_.camera}, std::pair{"CAN bus", &devices_.can},
      std::pair{"button", &devices_.button}};
  for (std::size_t i = 0; i < devices.size(); ++i) {
    const bool up = devices[i].second->up.load();
    if (up != device_up_[i]) {
      device_up_[i] = up;
      if (up) {
        spdlog::info("{} is up", devices[i].first);
      } else {
        spdlog::warn("{} is down ({} failures so far); retrying every second", devices[i].first,
                     devices[i].second->failures.load());
      }
    }
  }
}

void Supervisor::poll() {
  DaemonEvent event;
  while (channels_.events.tryPop(event)) {
    onEvent(event);
  }
  hw::ButtonEvent button;
  while (channels_.buttons.tryPop(button)) {
    onButton(button);
  }
  pollAutostart();
  pollTeachOutcome();
  logDevices();
}

void Supervisor::shutdown() {
  const Mode mode = snapshot().mode;
  const std::uint64_t before = recorder_.outcome().sequence;
  const ModeReply reply = ask(ModeRequest::Kind::kShutdown);
  if (!reply.ok) {
    spdlog::error("shutdown: {}", reply.reason);
  }
  if (mode == Mode::kTeaching) {
    for (int i = 0; i < 5000 && recorder_.outcome().sequence == before; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    const TeachOutcome o = recorder_.outcome();
    if (o.sequence != before && o.saved) {
      spdlog::info("teach of '{}' interrupted: kept up to {:.2f} m ({} frames), incomplete", o.name,
                   o.length_m, o.frames);
    }
  }
  poll();
}

}  // namespace divsnav::daemon
