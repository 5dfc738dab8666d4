#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "divsnav/core/params.h"
#include "divsnav/daemon/daemon_paths.h"
#include "divsnav/daemon/fault_monitor.h"
#include "divsnav/daemon/sim_control.h"
#include "divsnav/hardware/button.h"
#include "divsnav/hardware/camera.h"
#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/hardware/status_led.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/start_view.h"

namespace divsnav::daemon {

/// \brief The devices divsd runs on: the robot's (V4L2, SocketCAN, libgpiod, CLOCK_MONOTONIC)
/// or the simulated robot's (`--sim`). Borrowed; they must outlive the Daemon. The daemon runs
/// their lifecycles (the bus: configure/activate in start(), the others in their threads).
struct DaemonDevices {
  hw::Camera* camera = nullptr;
  hw::CanBus* bus = nullptr;
  hw::Button* button = nullptr;  ///< may be null: no teach button
  hw::Clock* clock = nullptr;
  SimControl* sim = nullptr;     ///< non-null only with --sim
  hw::StatusLed* led = nullptr;  ///< may be null: no status LED
};

/// \brief Thread priorities (SCHED_FIFO, 1 … 99) and whether to ask for them.
struct RealtimeSettings {
  bool enabled = true;  ///< try SCHED_FIFO and mlockall; warn and run on without when refused
  int command = 80;
  int can_receive = 75;
  int capture = 70;
  int estimation = 60;
  int button = 50;
  /// The CPU the time-critical threads (command loop, CAN receive, capture, button) are pinned
  /// to (-1: not pinned). Set by `divsd --sim` only, to the simulated world's CPU (see
  /// sim::LiveRobotOptions::world_cpu); on the robot the scheduler places them.
  int time_critical_cpu = -1;
};

/// \brief Everything the daemon's threads need, in the units they use (divsd's main derives it
/// from the configuration file, DaemonConfig).
struct DaemonSettings {
  core::DivsParams divs;
  nav::NavParams nav;
  int frame_width = 640;  ///< camera frames, pixels (frames of another size are dropped)
  int frame_height = 480;
  double camera_hfov_deg = 60.0;
  std::int64_t period_ns = 20'000'000;  ///< command loop, 50 Hz
  FaultLimits limits;
  bool auto_recover = true;
  hw::MotorControllerConfig link;
  std::uint16_t command_timeout_ms = 200;  ///< the firmware's deadman, set at start
  msg::RobotGeometry geometry;
  RealtimeSettings realtime;
  std::size_t max_route_frames = 40'000;  ///< selected frames a teach can hold
  double checkpoint_m = 1.0;              ///< teach checkpoint interval, metres
  nav::StartCheckParams start_check;      ///< `replay start`'s check of the route's start
  double led_slow_blink_hz = 1.0;
  double led_fast_blink_hz = 5.0;
  /// The flight recorder (MCAP segments in LOGS_DIR).
  struct FlightLog {
    bool enabled = true;
    std::int64_t keep_ns = 30LL * 60 * 1'000'000'000;
    std::uint64_t quota_bytes = 2048ull << 20;
    std::int64_t segment_ns = 60'000'000'000;
    int thumbnail_step = 4;      ///< thumbnails keep every n-th pixel of every n-th row
    int change_image_step = 4;   ///< change images keep every n-th pixel of every n-th row
    int change_image_every = 5;  ///< a change image with every n-th selected frame (0: none)
    /// Metadata records every segment starts with (name → key/value), e.g. the configuration.
    std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  } flight_log;
  /// The control socket systemd passed (socket activation, divsd.socket), which the daemon then
  /// owns; -1: the daemon makes RUNTIME_DIR/divsd.sock itself.
  int control_socket_fd = -1;
  /// TEST ONLY (`divsd --test-freeze-command-loop-after S`): the command loop stops turning
  /// after this many seconds, so that the service watchdog's restart can be tested; 0: never.
  double test_freeze_command_loop_after_s = 0.0;
  struct Autostart {
    bool enabled = false;
    std::string route = "latest";
    double delay_s = 5.0;
    bool wait_for_button = false;
  } autostart;
};

class DaemonImpl;

/// \brief divsd: the threads (capture, CAN receive, estimation, command loop, button, recorder,
/// control socket), their handoffs and their lifecycle (DESIGN.md §3).
///
/// start() opens the route store, the control socket and the CAN bus, allocates everything the
/// real-time threads use, and starts them; run() serves the control socket on the calling thread
/// until requestStop(), then stops the robot (a teach in progress is kept as interrupted),
/// joins every thread and closes the devices and files.
class Daemon {
 public:
  Daemon(DaemonSettings settings, DaemonPaths paths, DaemonDevices devices);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  Daemon(Daemon&&) = delete;
  Daemon& operator=(Daemon&&) = delete;

  /// \return why the daemon cannot start, or std::nullopt.
  [[nodiscard]] std::optional<std::string> start();
  /// \brief Serves until requestStop(); then shuts down. \return the exit status (0).
  int run();
  /// \brief Ends run() (thread-safe; from the signal thread).
  void requestStop();
  /// \brief Asks the control thread to dump the flight recorder into
  /// LOGS_DIR/dumps/divsd-YYYYmmddTHHMMSSZ.mcap (SIGUSR1; thread-safe).
  void requestLogDump();

 private:
  std::unique_ptr<DaemonImpl> impl_;
};

}  // namespace divsnav::daemon
