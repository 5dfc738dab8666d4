#include "divsnav/daemon/daemon_config.h"

#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "divsnav/config/table_reader.h"
#include "divsnav/config/table_writer.h"
#include "divsnav/core/ground_profile.h"
#include "divsnav/daemon/daemon_paths.h"

namespace divsnav::daemon {

namespace {

constexpr std::string_view kHexDigits = "0123456789abcdef";

using core::ParamInfo;

// ---- the single list of the daemon's keys -------------------------------------------------
//
// Each table's keys are declared once below, as (descriptor, field) pairs handed to a visitor:
// the reader, the writer, the range check and the equality all walk these lists. The visitor
// is called as visit(const ParamInfo&, int&|double&|bool&|Enum&|std::string&|GpioLine&), the
// references const when the config is. For strings and GPIO lines only the descriptor's name
// and description are used (and the GPIO line's offset range).

constexpr ParamInfo textKey(std::string_view name, std::string_view description) {
  ParamInfo info;
  info.name = name;
  info.description = description;
  return info;
}

constexpr ParamInfo lineKey(std::string_view description) {
  return ParamInfo::integer("line", "", 0, 1023, description);
}

// The camera mount keys: [control]'s ground descriptors under the names the scenarios'
// [camera] table uses (divs-sim scenarios spell them so too).
struct RenamedKey {
  std::string_view ground_name;
  std::string_view camera_name;
};
constexpr std::array<RenamedKey, 4> kCameraMountKeys = {{{"camera_hfov", "hfov_deg"},
                                                         {"camera_height", "mount_height_m"},
                                                         {"camera_pitch", "pitch_deg"},
                                                         {"camera_forward", "forward_offset_m"}}};

std::optional<std::string_view> cameraNameOf(std::string_view ground_name) {
  for (const RenamedKey& key : kCameraMountKeys) {
    if (key.ground_name == ground_name) {
      return key.camera_name;
    }
  }
  return std::nullopt;
}

/// [control]: the navigation parameters but the camera mount.
template <typename Config, typename Visitor>
void forEachControlKey(Config& c, Visitor&& visit) {
  nav::forEachNavParam(c.nav, [&visit](const ParamInfo& info, auto& value) {
    if (!cameraNameOf(info.name)) {
      visit(info, value);
    }
  });
}

template <typename Config, typename Visitor>
void forEachCameraKey(Config& c, Visitor&& visit) {
  visit(textKey("device", "V4L2 device: a path (/dev/video0, /dev/v4l/by-id/...) or an index"),
        c.camera.device);
  visit(ParamInfo::integer("width", "px", 16, 4096, "gray frame width"), c.camera.width_px);
  visit(ParamInfo::integer("height", "px", 16, 4096, "gray frame height"), c.camera.height_px);
  visit(ParamInfo::integer("fps", "frames/s", 1, 120, "frame rate asked of the driver"),
        c.camera.fps);
  visit(ParamInfo::enumeration("pixel_format", kCameraFormatNames,
                               "V4L2 format (auto: the first of GREY, YUYV, MJPG offered)"),
        c.camera.pixel_format);
  // The mount geometry's one home is the ground profile's parameters, in this order.
  for (const RenamedKey& key : kCameraMountKeys) {
    core::forEachGroundParam(c.nav.ground, [&](const ParamInfo& info, auto& value) {
      if (info.name == key.ground_name) {
        ParamInfo renamed = info;
        renamed.name = key.camera_name;
        visit(renamed, value);
      }
    });
  }
}

template <typename Config, typename Visitor>
void forEachCanKey(Config& c, Visitor&& visit) {
  visit(textKey("interface", "SocketCAN network interface (1 to 15 characters)"), c.can.interface);
  visit(ParamInfo::integer("node_id", "", 0, 63, "motor controller's node id (divsnav_can.h)"),
        c.can.node_id);
  visit(ParamInfo::integer("heartbeat_timeout_ms", "ms", 150, 60000,
                           "firmware heartbeat (10 Hz) silence that raises heartbeat_lost"),
        c.can.heartbeat_timeout_ms);
  visit(ParamInfo::integer("encoder_timeout_ms", "ms", 15, 60000,
                           "encoder report (100 Hz) silence after which the encoders are lost"),
        c.can.encoder_timeout_ms);
  visit(ParamInfo::integer("command_timeout_ms", "ms", 10, 5000,
                           "firmware deadman: wheels stop without a set-point for this long "
                           "(at least two loop periods)"),
        c.can.command_timeout_ms);
  visit(ParamInfo::real("left_wheel_radius_m", "m", 0.01, 1.0, "calibrated left wheel radius"),
        c.can.geometry.left_wheel_radius_m);
  visit(ParamInfo::real("right_wheel_radius_m", "m", 0.01, 1.0, "calibrated right wheel radius"),
        c.can.geometry.right_wheel_radius_m);
  visit(ParamInfo::real("track_width_m", "m", 0.05, 3.0,
                        "distance between the wheels' contact points"),
        c.can.geometry.track_width_m);
}

template <typename Config, typename Visitor>
void forEachButtonKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::boolean("enabled", "read the teach button"), c.button.enabled);
  visit(textKey("chip", "GPIO chip: a name (gpiochip0) or a path (/dev/gpiochip0)"), c.button.chip);
  visit(lineKey("the button's line: an offset on chip, or a line name (a string, searched on "
                "every chip)"),
        c.button.line);
  visit(ParamInfo::boolean("active_low", "pressed reads 0 (a button to ground, pull-up)"),
        c.button.active_low);
  visit(ParamInfo::integer("debounce_ms", "ms", 1, 1000, "a level counts once stable this long"),
        c.button.debounce_ms);
  visit(ParamInfo::integer("long_press_ms", "ms", 100, 60000,
                           "presses at least this long are long (replay the latest route); "
                           "longer than debounce_ms"),
        c.button.long_press_ms);
}

template <typename Config, typename Visitor>
void forEachLedKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::boolean("enabled", "drive the status LED"), c.led.enabled);
  visit(textKey("chip", "GPIO chip: a name (gpiochip0) or a path (/dev/gpiochip0)"), c.led.chip);
  visit(lineKey("the LED's line (not the button's): an offset on chip, or a line name "
                "(searched on every chip)"),
        c.led.line);
  visit(ParamInfo::boolean("active_low", "the LED lights when the line reads 0"), c.led.active_low);
  visit(ParamInfo::real("slow_blink_hz", "Hz", 0.1, 25.0, "blink rate while teaching"),
        c.led.slow_blink_hz);
  visit(
      ParamInfo::real("fast_blink_hz", "Hz", 0.1, 25.0, "blink rate in fault; above slow_blink_hz"),
      c.led.fast_blink_hz);
}

template <typename Config, typename Visitor>
void forEachLoopKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::integer("rate_hz", "Hz", 10, 500, "command loop rate"), c.loop.rate_hz);
  visit(ParamInfo::boolean("realtime",
                           "try SCHED_FIFO and mlockall (a warning and normal scheduling when "
                           "not permitted)"),
        c.loop.realtime);
  visit(ParamInfo::integer("command_priority", "", 1, 99, "SCHED_FIFO priority: command loop"),
        c.loop.command_priority);
  visit(ParamInfo::integer("can_receive_priority", "", 1, 99, "SCHED_FIFO priority: CAN receive"),
        c.loop.can_receive_priority);
  visit(ParamInfo::integer("capture_priority", "", 1, 99, "SCHED_FIFO priority: camera capture"),
        c.loop.capture_priority);
  visit(ParamInfo::integer("estimation_priority", "", 1, 99, "SCHED_FIFO priority: estimation"),
        c.loop.estimation_priority);
  visit(ParamInfo::integer("button_priority", "", 1, 99, "SCHED_FIFO priority: button"),
        c.loop.button_priority);
}

template <typename Config, typename Visitor>
void forEachSafetyKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::integer("camera_stale_ms", "ms", 10, 10000,
                           "no camera frame for this long raises camera_stale (at least two "
                           "frame periods)"),
        c.safety.camera_stale_ms);
  visit(ParamInfo::integer("odometry_stale_ms", "ms", 10, 10000,
                           "no odometry for this long raises odometry_stale"),
        c.safety.odometry_stale_ms);
  visit(ParamInfo::real("low_confidence_time_s", "s", 0.1, 3600.0,
                        "replay time without a usable estimate that raises low_confidence (see "
                        "low_confidence_distance)"),
        c.safety.low_confidence_time_s);
  visit(ParamInfo::enumeration("recovery", kRecoveryModeNames,
                               "leave fault once the cause cleared: by itself (auto) or on "
                               "divsctl recover (command)"),
        c.safety.recovery);
  visit(ParamInfo::integer("zero_command_deadline_ms", "ms", 1, 10000,
                           "target from a fault's onset to the first zero set-point, >= one loop "
                           "period (informational)"),
        c.safety.zero_command_deadline_ms);
}

template <typename Config, typename Visitor>
void forEachRoutesKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::real("checkpoint_m", "m", 0.1, 100.0,
                        "a teach is made durable every this many metres"),
        c.routes.checkpoint_m);
  visit(ParamInfo::real("max_route_length_m", "m", 1.0, 10000.0,
                        "longest route: sizes the preallocated route"),
        c.routes.max_route_length_m);
}

template <typename Config, typename Visitor>
void forEachAutostartKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::boolean("enabled", "replay a route at start-up"), c.autostart.enabled);
  visit(textKey("route", "\"latest\" (the newest route) or a route name ([A-Za-z0-9_-]{1,64})"),
        c.autostart.route);
  visit(ParamInfo::real("delay_s", "s", 0.0, 3600.0, "wait after start-up before the replay"),
        c.autostart.delay_s);
  visit(ParamInfo::boolean("wait_for_button",
                           "then wait for a short press of the button (needs [button] enabled)"),
        c.autostart.wait_for_button);
}

template <typename Config, typename Visitor>
void forEachLogKey(Config& c, Visitor&& visit) {
  visit(ParamInfo::enumeration("level", kLogLevelNames, "least severe level written"), c.log.level);
  visit(ParamInfo::boolean("flight_recorder",
                           "record what the robot saw and did as MCAP segments in LOGS_DIR"),
        c.log.flight_recorder);
  visit(ParamInfo::real("keep_minutes", "min", 1.0, 10080.0,
                        "keep this much of the flight recorder (and always the current teach or "
                        "replay)"),
        c.log.keep_minutes);
  visit(ParamInfo::real("quota_mb", "MB", 16.0, 1.0e6,
                        "the flight recorder's segments never take more; the oldest go first"),
        c.log.quota_mb);
  visit(ParamInfo::real("segment_s", "s", 5.0, 3600.0,
                        "a segment is finalized after this long (a crash loses at most one)"),
        c.log.segment_s);
  visit(ParamInfo::integer("thumbnail_step", "px", 1, 16,
                           "logged camera thumbnails keep every n-th pixel of every n-th row"),
        c.log.thumbnail_step);
  visit(ParamInfo::integer("change_image_step", "px", 1, 16,
                           "logged change images keep every n-th pixel of every n-th row"),
        c.log.change_image_step);
  visit(ParamInfo::integer("change_image_every", "frames", 0, 1000,
                           "a change image is logged with every n-th selected frame (0: none)"),
        c.log.change_image_every);
}

// The tables in file order: table(name, about, keys), about being what the table is for (the
// comment above it when printed) and keys(visitor) walking its key list.
template <typename Config, typename TableVisitor>
void forEachTable(Config& c, TableVisitor&& table) {
  table("divs", "The DiVS method (the paper's equations); the same table as in divs-sim scenarios.",
        [&c](auto&& visit) { core::forEachParam(c.divs, visit); });
  table("control",
        "Replay control and the floor profile; the same table as in divs-sim scenarios (the\n"
        "camera mount is set in [camera], as there).",
        [&c](auto&& visit) { forEachControlKey(c, visit); });
  table("camera", "The V4L2 camera and its mount on the robot.",
        [&c](auto&& visit) { forEachCameraKey(c, visit); });
  table("can", "The SocketCAN link to the motor controller, and the robot's geometry.",
        [&c](auto&& visit) { forEachCanKey(c, visit); });
  table("button",
        "The teach button (GPIO input): a short press starts or stops teaching, pauses or\n"
        "resumes a replay; a long press replays the latest route.",
        [&c](auto&& visit) { forEachButtonKey(c, visit); });
  table("led",
        "The status LED (GPIO output): off idle, slow blink teaching, on replaying, fast blink\n"
        "in fault.",
        [&c](auto&& visit) { forEachLedKey(c, visit); });
  table("loop", "The fixed-rate command loop and the threads' real-time scheduling.",
        [&c](auto&& visit) { forEachLoopKey(c, visit); });
  table("safety", "When the robot is stopped (zero set-points) and how it recovers.",
        [&c](auto&& visit) { forEachSafetyKey(c, visit); });
  table("routes", "The route store (STATE_DIR/routes/NAME.divsroute).",
        [&c](auto&& visit) { forEachRoutesKey(c, visit); });
  table("start_check",
        "Before a replay: the camera's view against the route's start view (kept with every\n"
        "route taught since); a robot not at the route's start is refused, not driven off. A\n"
        "route taught before has no start view: its start is not checked (logged).",
        [&c](auto&& visit) { nav::forEachStartCheckParam(c.start_check, visit); });
  table("autostart", "Replay at boot.", [&c](auto&& visit) { forEachAutostartKey(c, visit); });
  table("log", "Logging (to the journal under systemd, else to the console).",
        [&c](auto&& visit) { forEachLogKey(c, visit); });
}

// ---- reading --------------------------------------------------------------------------------

/// Reads each key of a list from one TableReader.
class KeyReader {
 public:
  explicit KeyReader(config::TableReader& reader) : reader_(reader) {}

  void operator()(const ParamInfo& info, std::string& value) {
    if (auto text = reader_.text(info.name)) {
      value = std::move(*text);
    }
  }
  void operator()(const ParamInfo& info, GpioLine& line) {
    const toml::node* node = reader_.take(info.name);
    if (node == nullptr) {
      return;
    }
    if (auto offset = node->value_exact<std::int64_t>();
        offset && *offset >= info.min && *offset <= info.max) {
      line = GpioLine{static_cast<int>(*offset), {}};
      return;
    }
    if (auto name = node->value_exact<std::string>(); name && !name->empty()) {
      line = GpioLine{0, std::move(*name)};
      return;
    }
    reader_.fail(*node, std::string(info.name) +
                            " must be a line offset in [0, 1023] or a "
                            "non-empty line name");
  }
  template <typename T>
  void operator()(const ParamInfo& info, T& value) {
    reader_.param(info, value);
  }

 private:
  config::TableReader& reader_;
};

void readTable(const toml::table& table, std::string_view name, DaemonConfig& c,
               config::Diagnostics& diagnostics) {
  config::TableReader reader(table, std::string(name), diagnostics);
  if (name == "control") {
    // As in scenarios: the mount is the camera's, so one value has one place in the file.
    for (const RenamedKey& key : kCameraMountKeys) {
      if (const toml::node* node = reader.take(key.ground_name)) {
        reader.fail(*node, std::string(key.ground_name) + " is set in [camera] (as " +
                               std::string(key.camera_name) + ")");
        return;
      }
    }
  }
  bool found = false;
  forEachTable(c, [&](std::string_view table_name, std::string_view, auto&& keys) {
    if (table_name == name) {
      found = true;
      keys(KeyReader(reader));
    }
  });
  if (!found) {
    diagnostics.fail(reader.line(), "unknown table [" + std::string(name) + "]");
    return;
  }
  reader.finish();
}

bool isKnownTable(std::string_view name) {
  const DaemonConfig c;
  bool found = false;
  forEachTable(c, [&](std::string_view table_name, std::string_view, auto&&) {
    found = found || table_name == name;
  });
  return found;
}

void readTables(const toml::table& root, DaemonConfig& c, config::Diagnostics& diagnostics) {
  for (auto&& [key, node] : root) {
    const std::string name(key.str());
    const int line = static_cast<int>(key.source().begin.line);
    const toml::table* table = node.as_table();
    if (!isKnownTable(name)) {
      diagnostics.fail(line, table != nullptr
                                 ? "unknown table [" + name + "]"
                                 : "unknown key " + name + " (every key belongs to a table)");
      return;
    }
    if (table == nullptr) {
      std::string message = name;
      message += " must be a table ([";
      message += name;
      message += "])";
      diagnostics.fail(line, message);
      return;
    }
    readTable(*table, name, c, diagnostics);
    if (!diagnostics.ok()) {
      return;
    }
  }
}

// ---- checking -------------------------------------------------------------------------------

/// A broken rule: the sentence, and the keys ("table.key", or "table") it is about, the one to
/// point at first.
struct Violation {
  std::string message;
  std::vector<std::string> keys;
};

std::string numberText(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// Every key's range (numbers) or spelling (enumerations) per its descriptor.
std::optional<Violation> checkRanges(const DaemonConfig& c) {
  std::optional<Violation> violation;
  forEachTable(c, [&](std::string_view table, std::string_view, auto&& keys) {
    keys([&](const ParamInfo& info, const auto& value) {
      using Value = std::decay_t<decltype(value)>;
      if (violation) {
        return;
      }
      const std::string key = std::string(table) + "." + std::string(info.name);
      if constexpr (std::is_enum_v<Value>) {
        if (static_cast<std::size_t>(value) >= info.spellings.size()) {
          violation = Violation{key + " has an unknown value", {key}};
        }
      } else if constexpr (std::is_same_v<Value, int> || std::is_same_v<Value, double>) {
        const auto v = static_cast<double>(value);
        if (!(v >= info.min && v <= info.max)) {  // NaN fails too
          violation = Violation{key + " = " + numberText(v) + " is outside [" +
                                    numberText(info.min) + ", " + numberText(info.max) + "]",
                                {key}};
        }
      } else if constexpr (std::is_same_v<Value, GpioLine>) {
        if (value.name.empty() && !(value.offset >= info.min && value.offset <= info.max)) {
          violation = Violation{
              key + " = " + std::to_string(value.offset) + " is outside [0, 1023]", {key}};
        }
      }
    });
  });
  return violation;
}

std::optional<Violation> checkRules(const DaemonConfig& c) {
  if (c.camera.device.empty()) {
    return Violation{"camera.device must not be empty", {"camera.device"}};
  }
  if (auto error = core::validate(c.divs)) {
    if (c.divs.correlation_window >= c.divs.bins) {
      return Violation{*error, {"divs.e", "divs.d"}};
    }
    return Violation{*error, {"divs"}};
  }
  if (auto error = nav::validate(c.nav)) {
    return Violation{*error, {"control"}};
  }
  if (auto error = nav::validate(c.start_check, c.nav.ground.camera_hfov_deg)) {
    return Violation{*error, {"start_check.search", "start_check.max_heading", "camera.hfov_deg"}};
  }
  if (c.nav.ground.bins != 0 && c.nav.ground.bins <= c.divs.correlation_window) {
    return Violation{"control.ground_bins = " + std::to_string(c.nav.ground.bins) +
                         " must be 0 (no floor profile) or above divs.e = " +
                         std::to_string(c.divs.correlation_window),
                     {"control.ground_bins", "divs.e"}};
  }
  if (auto error = core::validateForImage(c.divs, c.camera.width_px, c.camera.height_px)) {
    return Violation{"camera.width x camera.height = " + std::to_string(c.camera.width_px) + "x" +
                         std::to_string(c.camera.height_px) + " does not suit [divs]: " + *error,
                     {"camera.width", "camera.height", "divs.d", "divs.downscale"}};
  }
  if (c.can.interface.empty() || c.can.interface.size() > 15 ||
      c.can.interface.find_first_of("/ \t\n:") != std::string::npos) {
    return Violation{"can.interface = \"" + c.can.interface +
                         "\" is not a network interface name (1 to 15 characters, no '/', ':' "
                         "or space)",
                     {"can.interface"}};
  }
  const double period_ms = 1000.0 / c.loop.rate_hz;
  if (c.can.command_timeout_ms < 2.0 * period_ms) {
    return Violation{"can.command_timeout_ms = " + std::to_string(c.can.command_timeout_ms) +
                         " is shorter than two command periods (2 x 1000 / loop.rate_hz = " +
                         numberText(2.0 * period_ms) +
                         " ms): the firmware's deadman would stop the wheels between set-points",
                     {"can.command_timeout_ms", "loop.rate_hz"}};
  }
  if (c.button.chip.empty()) {
    return Violation{"button.chip must not be empty", {"button.chip"}};
  }
  if (c.button.long_press_ms <= c.button.debounce_ms) {
    return Violation{
        "button.long_press_ms = " + std::to_string(c.button.long_press_ms) +
            " must be longer than button.debounce_ms = " + std::to_string(c.button.debounce_ms),
        {"button.long_press_ms", "button.debounce_ms"}};
  }
  if (c.led.chip.empty()) {
    return Violation{"led.chip must not be empty", {"led.chip"}};
  }
  if (c.led.fast_blink_hz <= c.led.slow_blink_hz) {
    return Violation{"led.fast_blink_hz = " + numberText(c.led.fast_blink_hz) +
                         " must be above led.slow_blink_hz = " + numberText(c.led.slow_blink_hz),
                     {"led.fast_blink_hz", "led.slow_blink_hz"}};
  }
  const bool same_line = c.led.line.name.empty()
                             ? c.button.line.name.empty() && c.led.chip == c.button.chip &&
                                   c.led.line.offset == c.button.line.offset
                             : c.led.line.name == c.button.line.name;
  if (c.led.enabled && c.button.enabled && same_line) {
    return Violation{"led.line is the button's line (button.chip, button.line)",
                     {"led.line", "led.chip"}};
  }
  const double frame_period_ms = 1000.0 / c.camera.fps;
  if (c.safety.camera_stale_ms < 2.0 * frame_period_ms) {
    return Violation{"safety.camera_stale_ms = " + std::to_string(c.safety.camera_stale_ms) +
                         " is shorter than two frame periods (2 x 1000 / camera.fps = " +
                         numberText(2.0 * frame_period_ms) + " ms)",
                     {"safety.camera_stale_ms", "camera.fps"}};
  }
  if (c.safety.zero_command_deadline_ms < period_ms) {
    return Violation{
        "safety.zero_command_deadline_ms = " + std::to_string(c.safety.zero_command_deadline_ms) +
            " is shorter than one command period (1000 / loop.rate_hz = " + numberText(period_ms) +
            " ms)",
        {"safety.zero_command_deadline_ms", "loop.rate_hz"}};
  }
  if (c.routes.checkpoint_m > c.routes.max_route_length_m) {
    return Violation{
        "routes.checkpoint_m = " + numberText(c.routes.checkpoint_m) +
            " exceeds routes.max_route_length_m = " + numberText(c.routes.max_route_length_m),
        {"routes.checkpoint_m", "routes.max_route_length_m"}};
  }
  if (const std::size_t frames = routeCapacityFrames(c); frames > kMaxRouteFrames) {
    return Violation{"routes.max_route_length_m / divs.q = " + std::to_string(frames) +
                         " frames exceeds the route store's " + std::to_string(kMaxRouteFrames),
                     {"routes.max_route_length_m", "divs.q"}};
  }
  if (c.autostart.route != "latest") {
    if (auto error = routeNameError(c.autostart.route)) {
      return Violation{"autostart.route: " + *error, {"autostart.route"}};
    }
  }
  if (c.autostart.enabled && c.autostart.wait_for_button && !c.button.enabled) {
    return Violation{"autostart.wait_for_button needs button.enabled = true",
                     {"autostart.wait_for_button", "button.enabled"}};
  }
  return std::nullopt;
}

std::optional<Violation> check(const DaemonConfig& c) {
  if (auto violation = checkRanges(c)) {
    return violation;
  }
  return checkRules(c);
}

/// Records \a violation at the line of the first of its keys the document holds, else at its
/// table's line, else without a line.
void report(const Violation& violation, const toml::table& root, config::Diagnostics& diagnostics) {
  for (const std::string& key : violation.keys) {
    if (const toml::node* node = root.at_path(key).node()) {
      diagnostics.fail(config::lineOf(*node), violation.message);
      return;
    }
  }
  for (const std::string& key : violation.keys) {
    const std::string table = key.substr(0, key.find('.'));
    if (const toml::node* node = root.get(table)) {
      diagnostics.fail(config::lineOf(*node), violation.message);
      return;
    }
  }
  diagnostics.failWithoutLine(violation.message);
}

// ---- writing --------------------------------------------------------------------------------

// A TOML basic string: quotes, backslashes and control characters escaped.
std::string tomlString(std::string_view text) {
  std::string out(1, '"');
  for (const char ch : text) {
    const auto u = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (u < 0x20 || u == 0x7f) {
          out += "\\u00";  // \u%04x of a control character
          out += kHexDigits[u >> 4U];
          out += kHexDigits[u & 0xFU];
        } else {
          out.push_back(ch);
        }
    }
  }
  out.push_back('"');
  return out;
}

/// Writes each key of a list in TableWriter's layout (comment lines, then key = value).
class KeyWriter {
 public:
  explicit KeyWriter(std::string& out) : out_(out) {}

  void operator()(const ParamInfo& info, const std::string& value) {
    entry(info, "string", tomlString(value));
  }
  void operator()(const ParamInfo& info, const GpioLine& line) {
    entry(info, "integer in [0, 1023] or string",
          line.name.empty() ? std::to_string(line.offset) : tomlString(line.name));
  }
  template <typename T>
  void operator()(const ParamInfo& info, const T& value) {
    config::TableWriter writer("");
    writer.param(info, value);
    const std::string& text = writer.text();
    out_.append(text, text.find('\n') + 1);  // without the writer's "[]" line
  }

 private:
  void entry(const ParamInfo& info, std::string_view kind, const std::string& value) {
    out_.append("# ").append(info.description).append("\n# ").append(kind).append("\n");
    out_.append(info.name).append(" = ").append(value).append("\n\n");
  }

  std::string& out_;
};

template <typename Enum, std::size_t N>
std::string_view spelling(Enum value, const std::array<std::string_view, N>& names) {
  const auto index = static_cast<std::size_t>(value);
  return index < names.size() ? names[index] : "?";
}

}  // namespace

bool operator==(const CanConfig& a, const CanConfig& b) {
  return a.interface == b.interface && a.node_id == b.node_id &&
         a.heartbeat_timeout_ms == b.heartbeat_timeout_ms &&
         a.encoder_timeout_ms == b.encoder_timeout_ms &&
         a.command_timeout_ms == b.command_timeout_ms &&
         a.geometry.left_wheel_radius_m == b.geometry.left_wheel_radius_m &&
         a.geometry.right_wheel_radius_m == b.geometry.right_wheel_radius_m &&
         a.geometry.track_width_m == b.geometry.track_width_m;
}

namespace {

// The values of a parameter list, in order, for comparing two parameter sets through their one
// declaration.
template <typename ForEach>
std::vector<double> valuesOf(ForEach&& for_each) {
  std::vector<double> values;
  for_each([&values](const ParamInfo&, const auto& value) {
    if constexpr (std::is_enum_v<std::decay_t<decltype(value)>>) {
      values.push_back(static_cast<double>(static_cast<std::size_t>(value)));
    } else {
      values.push_back(static_cast<double>(value));
    }
  });
  return values;
}

}  // namespace

bool operator==(const DaemonConfig& a, const DaemonConfig& b) {
  const auto divs = [](const DaemonConfig& c) {
    return valuesOf([&c](auto&& visit) { core::forEachParam(c.divs, visit); });
  };
  const auto nav = [](const DaemonConfig& c) {
    return valuesOf([&c](auto&& visit) { nav::forEachNavParam(c.nav, visit); });
  };
  const auto start_check = [](const DaemonConfig& c) {
    return valuesOf([&c](auto&& visit) { nav::forEachStartCheckParam(c.start_check, visit); });
  };
  return divs(a) == divs(b) && nav(a) == nav(b) && a.nav.ground == b.nav.ground &&
         a.camera == b.camera && a.can == b.can && a.button == b.button && a.led == b.led &&
         a.loop == b.loop && a.safety == b.safety && a.routes == b.routes &&
         a.autostart == b.autostart && a.log == b.log && start_check(a) == start_check(b);
}

namespace {

std::optional<DaemonConfig> fromDocument(const std::optional<toml::table>& root,
                                         config::Diagnostics& diagnostics) {
  if (!root || !diagnostics.ok()) {
    return std::nullopt;
  }
  DaemonConfig c;
  readTables(*root, c, diagnostics);
  if (!diagnostics.ok()) {
    return std::nullopt;
  }
  if (auto violation = check(c)) {
    report(*violation, *root, diagnostics);
    return std::nullopt;
  }
  return c;
}

}  // namespace

namespace {

// config::parse(), but a syntax error's description is kept on one line: toml++ quotes the
// offending character, which can be a line break or another control character.
std::optional<toml::table> parseDocument(std::string_view text, config::Diagnostics& diagnostics) {
  try {
    return toml::parse(text, diagnostics.source());
  } catch (const toml::parse_error& e) {
    std::string description;
    for (const char ch : e.description()) {
      const auto u = static_cast<unsigned char>(ch);
      if (u < 0x20 || u == 0x7f) {
        description += "\\x";  // \x%02x
        description += kHexDigits[u >> 4U];
        description += kHexDigits[u & 0xFU];
      } else {
        description.push_back(ch);
      }
    }
    diagnostics.fail(static_cast<int>(e.source().begin.line), description);
    return std::nullopt;
  }
}

}  // namespace

std::optional<DaemonConfig> parseDaemonConfig(std::string_view text,
                                              config::Diagnostics& diagnostics) {
  return fromDocument(parseDocument(text, diagnostics), diagnostics);
}

std::optional<DaemonConfig> loadDaemonConfig(config::Diagnostics& diagnostics) {
  std::error_code ec;
  if (std::filesystem::is_directory(diagnostics.source(), ec)) {
    diagnostics.failWithoutLine("is a directory, not a configuration file");
    return std::nullopt;
  }
  std::ifstream in(diagnostics.source(), std::ios::binary);
  if (!in) {
    diagnostics.failWithoutLine("cannot open the file");
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();  // (an empty file sets text's failbit: it is an empty configuration)
  return parseDaemonConfig(text.str(), diagnostics);
}

std::string printDaemonConfig(const DaemonConfig& config) {
  std::string out =
      "# divsd configuration. Every key is optional: an absent key keeps its default; an\n"
      "# unknown table or key is an error. Above each key: what it sets, then its kind, range\n"
      "# and unit. Check a file with `divsd --check-config FILE`; print the effective\n"
      "# configuration with `divsd --print-config [--config FILE]`.\n";
  forEachTable(config, [&out](std::string_view name, std::string_view about, auto&& keys) {
    if (!out.ends_with("\n\n")) {
      out.append("\n");  // a blank line before each table
    }
    while (!about.empty()) {  // one "# " per line
      const auto end = about.find('\n');
      out.append("# ").append(about.substr(0, end)).append("\n");
      about = end == std::string_view::npos ? std::string_view{} : about.substr(end + 1);
    }
    out.append("[").append(name).append("]\n");
    keys(KeyWriter(out));
  });
  while (out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n') {
    out.pop_back();
  }
  return out;
}

std::optional<std::string> validate(const DaemonConfig& config) {
  if (auto violation = check(config)) {
    return violation->message;
  }
  return std::nullopt;
}

std::size_t routeCapacityFrames(const DaemonConfig& config) {
  const double frames =
      std::ceil(config.routes.max_route_length_m / config.divs.selection_distance_m);
  if (!(frames < 1e15)) {  // a q of 0 or NaN: beyond any limit
    return static_cast<std::size_t>(1e15);
  }
  return static_cast<std::size_t>(frames) + 1;
}

hw::V4l2CameraConfig v4l2CameraConfig(const CameraConfig& camera) {
  hw::V4l2CameraConfig v4l2;
  v4l2.device = camera.device;
  v4l2.width = camera.width_px;
  v4l2.height = camera.height_px;
  v4l2.fps = camera.fps;
  switch (camera.pixel_format) {
    case CameraFormat::kAuto:
      break;  // the backend's own preference: GREY, YUYV, MJPG
    case CameraFormat::kGrey:
      v4l2.formats = {hw::PixelFormat::kGrey};
      break;
    case CameraFormat::kYuyv:
      v4l2.formats = {hw::PixelFormat::kYuyv};
      break;
    case CameraFormat::kMjpeg:
      v4l2.formats = {hw::PixelFormat::kMjpeg};
      break;
  }
  return v4l2;
}

hw::MotorControllerConfig motorControllerConfig(const CanConfig& can) {
  hw::MotorControllerConfig mc;
  mc.node_id = static_cast<std::uint8_t>(can.node_id);
  mc.heartbeat_timeout_ns = std::int64_t{can.heartbeat_timeout_ms} * 1'000'000;
  mc.encoder_timeout_ns = std::int64_t{can.encoder_timeout_ms} * 1'000'000;
  return mc;
}

hw::DebounceConfig debounceConfig(const ButtonConfig& button) {
  return hw::DebounceConfig{std::int64_t{button.debounce_ms} * 1'000'000,
                            std::int64_t{button.long_press_ms} * 1'000'000};
}

hw::GpioButtonConfig gpioButtonConfig(const ButtonConfig& button) {
  hw::GpioButtonConfig c;
  c.active_low = button.active_low;
  c.debounce = debounceConfig(button);
  if (button.line.name.empty()) {
    c.chip = button.chip;
    c.line_offset = static_cast<unsigned>(button.line.offset);
  } else {
    c.line_name = button.line.name;
  }
  return c;
}

std::string_view toString(CameraFormat value) {
  return spelling(value, kCameraFormatNames);
}
std::string_view toString(RecoveryMode value) {
  return spelling(value, kRecoveryModeNames);
}
std::string_view toString(LogLevel value) {
  return spelling(value, kLogLevelNames);
}

}  // namespace divsnav::daemon
