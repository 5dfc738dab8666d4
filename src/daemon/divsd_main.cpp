// divsd: the DiVS teach-and-repeat daemon (DESIGN.md §4).
//
//   divsd [--config FILE] [--state-dir DIR] [--runtime-dir DIR] [--logs-dir DIR]
//         [--sim SCENARIO.toml [--sim-speed K]]
//   (under systemd: Type=notify, the watchdog, and the control socket of divsd.socket)
//   divsd --check-config FILE
//   divsd --print-config [--config FILE]

#include <pthread.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "divsnav/config/diagnostics.h"
#include "divsnav/daemon/daemon.h"
#include "divsnav/daemon/daemon_config.h"
#include "divsnav/daemon/daemon_paths.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/hardware/gpio_button.h"
#include "divsnav/hardware/socketcan_bus.h"
#include "divsnav/hardware/status_led.h"
#include "divsnav/hardware/v4l2_camera.h"
#include "realtime.h"
#include "sim_robot_devices.h"
#include "systemd_notifier.h"

namespace {

using namespace divsnav;

constexpr int kExitUsage = 2;
constexpr int kExitStartFailed = 1;
constexpr const char* kDefaultConfig = "/etc/divsd/divsd.toml";

/// The configuration file: --config, else $CONFIGURATION_DIRECTORY/divsd.toml (systemd), else
/// /etc/divsd/divsd.toml when it exists; empty: the defaults.
std::string configPath(const std::string& option) {
  if (!option.empty()) {
    return option;
  }
  if (const char* dir = std::getenv("CONFIGURATION_DIRECTORY"); dir != nullptr && *dir != '\0') {
    std::string first(dir);
    first = first.substr(0, first.find(':'));
    std::string path = first + "/divsd.toml";
    if (std::filesystem::exists(path)) {
      return path;
    }
  }
  return std::filesystem::exists(kDefaultConfig) ? kDefaultConfig : "";
}

std::optional<daemon::DaemonConfig> readConfig(const std::string& path) {
  if (path.empty()) {
    return daemon::DaemonConfig{};
  }
  config::Diagnostics diagnostics(path);
  std::optional<daemon::DaemonConfig> c = daemon::loadDaemonConfig(diagnostics);
  if (!c) {
    std::cerr << (diagnostics.error() ? diagnostics.error()->message : path + ": invalid") << "\n";
    return std::nullopt;
  }
  if (auto e = daemon::validate(*c)) {
    std::cerr << *e << "\n";
    return std::nullopt;
  }
  return c;
}

void setUpLogging(const daemon::DaemonConfig& c) {
  std::shared_ptr<spdlog::logger> logger;
  if (std::getenv("JOURNAL_STREAM") != nullptr) {
    // Run by systemd: straight to the journal, with priorities (no timestamps of our own).
    logger = std::make_shared<spdlog::logger>(
        "divsd", std::make_shared<spdlog::sinks::systemd_sink_mt>("divsd"));
    logger->set_pattern("%v");
  } else {
    logger = spdlog::stderr_color_mt("divsd");
    logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  }
  static constexpr std::array<spdlog::level::level_enum, 5> kLevels = {
      spdlog::level::trace, spdlog::level::debug, spdlog::level::info, spdlog::level::warn,
      spdlog::level::err};
  logger->set_level(kLevels[static_cast<std::size_t>(c.log.level)]);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

/// The metadata records every flight-log segment starts with: the program, and the effective
/// configuration \a c.
using FlightLogMetadataList = decltype(daemon::DaemonSettings::FlightLog::metadata);
FlightLogMetadataList flightLogMetadata(const daemon::DaemonConfig& c) {
  return {
      {"divsd",
       {{"program", "divsd"}, {"version", DIVSNAV_VERSION}, {"format", "divsnav flight log 1"}}},
      {"config", {{"divsd.toml", daemon::printDaemonConfig(c)}}}};
}

daemon::DaemonSettings settingsFrom(const daemon::DaemonConfig& c) {
  daemon::DaemonSettings s;
  s.divs = c.divs;
  s.nav = c.nav;
  s.frame_width = c.camera.width_px;
  s.frame_height = c.camera.height_px;
  s.camera_hfov_deg = c.nav.ground.camera_hfov_deg;
  s.period_ns = c.loop.period_ns();
  s.limits.camera_stale_ns = static_cast<std::int64_t>(c.safety.camera_stale_ms) * 1'000'000;
  s.limits.odometry_stale_ns = static_cast<std::int64_t>(c.safety.odometry_stale_ms) * 1'000'000;
  s.limits.heartbeat_timeout_ns = static_cast<std::int64_t>(c.can.heartbeat_timeout_ms) * 1'000'000;
  s.limits.low_confidence_ns = static_cast<std::int64_t>(c.safety.low_confidence_time_s * 1e9);
  s.auto_recover = c.safety.recovery == daemon::RecoveryMode::kAuto;
  s.link = daemon::motorControllerConfig(c.can);
  s.command_timeout_ms = static_cast<std::uint16_t>(c.can.command_timeout_ms);
  s.geometry = c.can.geometry;
  s.realtime.enabled = c.loop.realtime;
  s.realtime.command = c.loop.command_priority;
  s.realtime.can_receive = c.loop.can_receive_priority;
  s.realtime.capture = c.loop.capture_priority;
  s.realtime.estimation = c.loop.estimation_priority;
  s.realtime.button = c.loop.button_priority;
  s.max_route_frames = daemon::routeCapacityFrames(c);
  s.checkpoint_m = c.routes.checkpoint_m;
  s.start_check = c.start_check;
  s.led_slow_blink_hz = c.led.slow_blink_hz;
  s.led_fast_blink_hz = c.led.fast_blink_hz;
  s.flight_log.enabled = c.log.flight_recorder;
  s.flight_log.keep_ns = static_cast<std::int64_t>(c.log.keep_minutes * 60e9);
  s.flight_log.quota_bytes = static_cast<std::uint64_t>(c.log.quota_mb * 1024.0 * 1024.0);
  s.flight_log.segment_ns = static_cast<std::int64_t>(c.log.segment_s * 1e9);
  s.flight_log.thumbnail_step = c.log.thumbnail_step;
  s.flight_log.change_image_step = c.log.change_image_step;
  s.flight_log.change_image_every = c.log.change_image_every;
  s.flight_log.metadata = flightLogMetadata(c);
  s.autostart.enabled = c.autostart.enabled;
  s.autostart.route = c.autostart.route;
  s.autostart.delay_s = c.autostart.delay_s;
  s.autostart.wait_for_button = c.autostart.wait_for_button;
  return s;
}

/// Under --sim the scenario sets the method, the camera size and the robot's geometry: the
/// configuration the daemon runs with is the file's with those replaced (what its flight log
/// must say it ran with), and the scenario itself goes into the log beside it.
void useSimulatedRobotMetadata(const daemon::DaemonConfig& file_config, const std::string& scenario,
                               daemon::DaemonSettings& settings) {
  daemon::DaemonConfig effective = file_config;
  effective.divs = settings.divs;
  effective.nav = settings.nav;
  effective.camera.width_px = settings.frame_width;
  effective.camera.height_px = settings.frame_height;
  effective.can.geometry = settings.geometry;
  settings.flight_log.metadata = flightLogMetadata(effective);
  std::ifstream in(scenario);
  std::ostringstream text;
  text << in.rdbuf();
  settings.flight_log.metadata.push_back(
      {"scenario", {{"scenario.toml", text.str()}, {"file", scenario}}});
}

/// SIGTERM / SIGINT end the daemon, SIGUSR1 dumps the flight recorder: a thread waits for them
/// (blocked everywhere else).
class SignalWatcher {
 public:
  SignalWatcher() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGTERM);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGHUP);
    sigaddset(&set_, SIGUSR1);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);  // inherited by every thread started later
  }
  void watch(daemon::Daemon& d) {
    thread_ = std::thread([this, &d] {
      daemon::nameThread("divsd-signals");
      int signal = 0;
      while (sigwait(&set_, &signal) == 0) {
        if (signal == SIGHUP) {
          continue;  // no reload: the configuration is read at start
        }
        if (signal == SIGUSR1) {
          d.requestLogDump();
          continue;
        }
        spdlog::info("signal {}: stopping", signal == SIGTERM ? "SIGTERM" : "SIGINT");
        d.requestStop();
        return;
      }
    });
    thread_.detach();
  }

 private:
  sigset_t set_{};
  std::thread thread_;
};

int run(int argc, char** argv) {
  CLI::App app{"divsd: teach a route once, replay it with a webcam and wheel encoders"};
  std::string config_file;
  std::string check_file;
  bool print_config = false;
  daemon::PathOptions paths;
  std::string scenario_file;
  double sim_speed = 1.0;
  app.add_option("--config", config_file, "configuration file (default /etc/divsd/divsd.toml)");
  app.add_option("--check-config", check_file, "check FILE and exit (0 valid, 2 invalid)");
  app.add_flag("--print-config", print_config, "print the effective configuration as TOML");
  app.add_option("--state-dir", paths.state_dir,
                 "routes (default $STATE_DIRECTORY, /var/lib/divsd)");
  app.add_option("--runtime-dir", paths.runtime_dir,
                 "control socket (default $RUNTIME_DIRECTORY, /run/divsd)");
  app.add_option("--logs-dir", paths.logs_dir,
                 "flight recorder (default $LOGS_DIRECTORY, /var/log/divsd)");
  auto* sim_option =
      app.add_option("--sim", scenario_file, "run on the simulated robot of SCENARIO.toml");
  app.add_option("--sim-speed", sim_speed, "simulated time runs K times faster than wall time")
      ->check(CLI::Range(0.1, 100.0))
      ->needs(sim_option);
  // TEST ONLY, hidden from --help: the systemd boot test's stuck command loop (the service
  // watchdog must restart divsd). Nothing but this explicit option can freeze it.
  double test_freeze_s = 0.0;
  app.add_option("--test-freeze-command-loop-after", test_freeze_s,
                 "TEST ONLY: the command loop stops after S seconds")
      ->check(CLI::Range(0.1, 3600.0))
      ->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }

  if (!check_file.empty()) {
    if (!std::filesystem::exists(check_file) && !std::filesystem::is_symlink(check_file)) {
      std::cerr << check_file << ": cannot open the file\n";
      return kExitUsage;
    }
    return readConfig(check_file) ? 0 : kExitUsage;
  }
  const std::string path = configPath(config_file);
  std::optional<daemon::DaemonConfig> config = readConfig(path);
  if (!config) {
    return kExitUsage;
  }
  if (print_config) {
    std::cout << daemon::printDaemonConfig(*config);
    return 0;
  }

  SignalWatcher signals;  // before any thread starts
  setUpLogging(*config);
  spdlog::info("configuration: {}", path.empty() ? "the defaults" : path);
  daemon::DaemonSettings settings = settingsFrom(*config);
  settings.test_freeze_command_loop_after_s = test_freeze_s;
  // Socket activation (divsd.socket): systemd made and listens on the control socket.
  if (auto e = daemon::activatedControlSocket(&settings.control_socket_fd)) {
    spdlog::error("cannot start: {}", *e);
    return kExitStartFailed;
  }
  const daemon::DaemonPaths dirs = daemon::resolvePaths(
      paths, [](const char* name) -> const char* { return std::getenv(name); });

  daemon::DaemonDevices devices;
  std::optional<daemon::SimRobotDevices> sim_robot;
  std::unique_ptr<hw::V4l2Camera> camera;
  std::unique_ptr<hw::SocketCanBus> bus;
  std::unique_ptr<hw::GpioButton> button;
  std::unique_ptr<hw::StatusLed> led;
  hw::MonotonicClock monotonic;
  if (!scenario_file.empty()) {
    std::string error;
    sim_robot = daemon::makeSimRobotDevices(scenario_file, sim_speed, settings, &error);
    if (!sim_robot) {
      std::cerr << error << "\n";
      return kExitUsage;
    }
    devices = sim_robot->devices();
    useSimulatedRobotMetadata(*config, scenario_file, settings);
    spdlog::info("simulated robot: {} at {}x wall speed", scenario_file, sim_speed);
  } else {
    camera = std::make_unique<hw::V4l2Camera>(daemon::v4l2CameraConfig(config->camera));
    hw::SocketCanConfig can;
    can.interface = config->can.interface;
    bus = std::make_unique<hw::SocketCanBus>(can);
    if (config->button.enabled) {
      button = std::make_unique<hw::GpioButton>(daemon::gpioButtonConfig(config->button));
    }
    devices = {camera.get(), bus.get(), button.get(), &monotonic, nullptr, nullptr};
  }
  if (config->led.enabled) {
    hw::StatusLedConfig c;
    c.active_low = config->led.active_low;
    if (config->led.line.name.empty()) {
      c.chip = config->led.chip;
      c.line_offset = static_cast<unsigned>(config->led.line.offset);
    } else {
      c.line_name = config->led.line.name;
    }
    led = std::make_unique<hw::StatusLed>(c);
    devices.led = led.get();
  }

  daemon::Daemon d(settings, dirs, devices);
  if (auto e = d.start()) {
    spdlog::error("cannot start: {}", *e);
    return kExitStartFailed;
  }
  signals.watch(d);
  const int status = d.run();
  if (sim_robot) {
    sim_robot->robot->stop();
  }
  return status;
}

}  // namespace

// The edge: an exception run() lets through (CLI11, std::bad_alloc) becomes one logged line and
// exit status 1 rather than std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "divsd: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "divsd: unknown exception\n";
  }
  return kExitStartFailed;
}
