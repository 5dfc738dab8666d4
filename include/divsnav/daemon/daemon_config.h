#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "divsnav/config/diagnostics.h"
#include "divsnav/core/params.h"
#include "divsnav/hardware/debouncer.h"
#include "divsnav/hardware/gpio_button.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/hardware/v4l2_camera.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/nav/nav_params.h"
#include "divsnav/nav/start_view.h"

namespace divsnav::daemon {

/// \brief The camera pixel format divsd asks the V4L2 backend for.
enum class CameraFormat {
  kAuto,   ///< the first of GREY, YUYV, MJPG the device offers
  kGrey,   ///< V4L2 GREY only
  kYuyv,   ///< V4L2 YUYV only
  kMjpeg,  ///< V4L2 MJPG only
};
/// \brief Spellings of CameraFormat (V4L2 fourcc codes), indexed by the enumerator's value.
inline constexpr std::array<std::string_view, 4> kCameraFormatNames = {"auto", "GREY", "YUYV",
                                                                       "MJPG"};

/// \brief How divsd leaves the `fault` mode once the fault's cause has cleared.
enum class RecoveryMode {
  kAuto,     ///< by itself: the robot stays stopped (a replay goes to `paused`)
  kCommand,  ///< only on `divsctl recover`
};
inline constexpr std::array<std::string_view, 2> kRecoveryModeNames = {"auto", "command"};

/// \brief The least severe log level divsd writes.
enum class LogLevel { kTrace, kDebug, kInfo, kWarn, kError };
inline constexpr std::array<std::string_view, 5> kLogLevelNames = {"trace", "debug", "info", "warn",
                                                                   "error"};

/// \brief A GPIO line: by its offset on a chip, or by its name.
///
/// In a config file `line = 17` (an offset on `chip`) or `line = "teach_button"` (a name,
/// searched on every chip; `chip` is then unused).
struct GpioLine {
  int offset = 0;    ///< offset on the chip, [0, 1023]; meaningful only when name is empty
  std::string name;  ///< the line's name; empty: the line is chip + offset
  friend bool operator==(const GpioLine& a, const GpioLine& b) {
    return a.name == b.name && (!a.name.empty() || a.offset == b.offset);
  }
};

/// \brief `[camera]`: the V4L2 camera. Its mount geometry (hfov_deg, mount_height_m, pitch_deg,
/// forward_offset_m in the file) lives in DaemonConfig::nav.ground, its one home.
struct CameraConfig {
  /// A path (`/dev/video0`, `/dev/v4l/by-id/…`) or an index ("0"); never empty.
  std::string device = "/dev/video0";
  int width_px = 640;   ///< wanted gray frame width, [16, 4096] pixels (key `width`)
  int height_px = 480;  ///< wanted gray frame height, [16, 4096] pixels (key `height`)
  int fps = 30;         ///< wanted frame rate, [1, 120] frames/s
  CameraFormat pixel_format = CameraFormat::kAuto;
  friend bool operator==(const CameraConfig&, const CameraConfig&) = default;
};

/// \brief `[can]`: the SocketCAN link to the motor controller and the robot's geometry.
struct CanConfig {
  std::string interface = "can0";  ///< network interface, 1 … 15 characters
  int node_id = 1;                 ///< firmware node id, [0, 63]
  /// No firmware HEARTBEAT (10 Hz) for this long: heartbeat_lost, [150, 60000] ms.
  int heartbeat_timeout_ms = 300;
  /// No ENCODER_POSITIONS (100 Hz) for this long: the receiver reports the encoders lost,
  /// [15, 60000] ms.
  int encoder_timeout_ms = 50;
  /// The firmware's deadman, sent with SET_COMMAND_TIMEOUT: it stops the wheels when no
  /// set-point arrives for this long, [10, 5000] ms (divsnav_can.h); at least two loop periods.
  int command_timeout_ms = 200;
  /// Wheel radii [0.01, 1] m, track width [0.05, 3] m (keys left_wheel_radius_m,
  /// right_wheel_radius_m, track_width_m).
  msg::RobotGeometry geometry;
  friend bool operator==(const CanConfig& a, const CanConfig& b);
};

/// \brief `[button]`: the teach button on a GPIO input line.
struct ButtonConfig {
  bool enabled = true;
  std::string chip = "gpiochip0";  ///< chip name or /dev/gpiochipN path; never empty
  GpioLine line;                   ///< key `line`: an offset on chip or a line name
  bool active_low = true;          ///< pressed reads 0 (a button to ground with a pull-up)
  int debounce_ms = 20;            ///< settle time, [1, 1000] ms
  int long_press_ms = 2000;        ///< presses this long are long, [100, 60000] ms; > debounce
  friend bool operator==(const ButtonConfig&, const ButtonConfig&) = default;
};

/// \brief `[led]`: the optional status LED on a GPIO output line (off idle, slow blink
/// teaching, on replaying, fast blink fault).
struct LedConfig {
  bool enabled = false;
  std::string chip = "gpiochip0";  ///< chip name or /dev/gpiochipN path; never empty
  GpioLine line{1, {}};            ///< key `line`: an offset on chip or a line name
  bool active_low = false;         ///< the LED lights when the line reads 0
  double slow_blink_hz = 1.0;      ///< blink rate while teaching, [0.1, 25] Hz
  double fast_blink_hz = 5.0;      ///< blink rate in fault, [0.1, 25] Hz; > slow_blink_hz
  friend bool operator==(const LedConfig&, const LedConfig&) = default;
};

/// \brief `[loop]`: the fixed-rate command loop and the threads' scheduling.
struct LoopConfig {
  int rate_hz = 50;      ///< command loop rate, [10, 500] Hz
  bool realtime = true;  ///< try SCHED_FIFO and mlockall (a warning and normal scheduling if not)
  /// SCHED_FIFO priorities per thread, [1, 99] (used when realtime).
  int command_priority = 80;
  int can_receive_priority = 75;
  int capture_priority = 70;
  int estimation_priority = 60;
  int button_priority = 50;
  /// \brief The command loop's period, nanoseconds (1e9 / rate_hz, truncated).
  [[nodiscard]] std::int64_t period_ns() const { return 1'000'000'000 / rate_hz; }
  friend bool operator==(const LoopConfig&, const LoopConfig&) = default;
};

/// \brief `[safety]`: when the command loop stops the robot. The low-confidence distance is
/// nav::NavParams::low_confidence_distance_m (`[control] low_confidence_distance`), its one home.
struct SafetyConfig {
  int camera_stale_ms = 300;    ///< no camera frame for this long: camera_stale, [10, 10000] ms
  int odometry_stale_ms = 100;  ///< no odometry for this long: odometry_stale, [10, 10000] ms
  /// No usable estimate for this long while replaying: low_confidence, [0.1, 3600] s.
  double low_confidence_time_s = 3.0;
  RecoveryMode recovery = RecoveryMode::kAuto;
  /// Target from a fault's onset to the first zero set-point on the bus, [1, 10000] ms; recorded
  /// with each fault (informational), at least one loop period.
  int zero_command_deadline_ms = 100;
  friend bool operator==(const SafetyConfig&, const SafetyConfig&) = default;
};

/// \brief `[routes]`: the route store.
struct RoutesConfig {
  double checkpoint_m = 1.0;          ///< teach checkpoint spacing, [0.1, 100] m
  double max_route_length_m = 500.0;  ///< sizes the preallocated route, [1, 10000] m
  friend bool operator==(const RoutesConfig&, const RoutesConfig&) = default;
};

/// \brief `[autostart]`: replay at boot.
struct AutostartConfig {
  bool enabled = false;
  std::string route = "latest";  ///< "latest" (the newest route) or a route name
  double delay_s = 5.0;          ///< wait after start-up, [0, 3600] s
  bool wait_for_button = false;  ///< then wait for a short press (needs button.enabled)
  friend bool operator==(const AutostartConfig&, const AutostartConfig&) = default;
};

/// \brief `[log]`.
struct LogConfig {
  LogLevel level = LogLevel::kInfo;
  bool flight_recorder = true;  ///< MCAP segments in LOGS_DIR
  double keep_minutes = 30.0;   ///< [1, 10080] min; the current teach or replay is always kept
  double quota_mb = 2048.0;     ///< all segments together, [16, 1e6] MB
  double segment_s = 60.0;      ///< segment length, [5, 3600] s
  int thumbnail_step = 4;       ///< thumbnails keep every n-th pixel, [1, 16]
  int change_image_step = 4;    ///< change images keep every n-th pixel, [1, 16]
  int change_image_every = 5;   ///< a change image every n-th selected frame, [0, 1000]; 0 none
  friend bool operator==(const LogConfig&, const LogConfig&) = default;
};

/// \brief Everything divsd's configuration file sets; the defaults are config/divsd.toml.
///
/// Tables: [divs] and [control] are the method's parameters, the same tables as in divs-sim
/// scenarios (copy them between the two); [camera], [can], [button], [led], [loop], [safety],
/// [routes], [start_check], [autostart], [log] the daemon's. A plain value; thread safety: none
/// needed.
struct DaemonConfig {
  core::DivsParams divs;  ///< [divs]: core::forEachParam
  /// [control]: nav::forEachNavParam, except the camera mount (nav.ground.camera_height_m,
  /// camera_pitch_deg, camera_hfov_deg, camera_forward_m), which [camera] sets.
  nav::NavParams nav;
  CameraConfig camera;
  CanConfig can;
  ButtonConfig button;
  LedConfig led;
  LoopConfig loop;
  SafetyConfig safety;
  RoutesConfig routes;
  /// [start_check]: nav::forEachStartCheckParam — when `replay start` refuses a robot that is
  /// not at the route's start.
  nav::StartCheckParams start_check;
  AutostartConfig autostart;
  LogConfig log;
};

/// \brief Field-by-field equality (the method's parameters through their descriptor lists).
[[nodiscard]] bool operator==(const DaemonConfig& a, const DaemonConfig& b);

/// \brief Most selected frames a route may hold (routeCapacityFrames() is checked against it).
inline constexpr std::size_t kMaxRouteFrames = 1'000'000;

/// \brief Parses divsd's configuration from \a text, named diagnostics.source(): every key
/// absent keeps its default, then validate() runs.
/// \return the configuration, or std::nullopt with the first error recorded in \a diagnostics:
/// "SOURCE:LINE: table.key …" (syntax errors, unknown tables and keys, wrong types, values out
/// of range, bad choices, broken cross-field rules at the line of the key they name first, or
/// "SOURCE: …" when that key and its table are absent). Never throws.
[[nodiscard]] std::optional<DaemonConfig> parseDaemonConfig(std::string_view text,
                                                            config::Diagnostics& diagnostics);

/// \brief Reads and parses the file diagnostics.source() (see parseDaemonConfig()); a file that
/// cannot be read gives "PATH: cannot open the file".
[[nodiscard]] std::optional<DaemonConfig> loadDaemonConfig(config::Diagnostics& diagnostics);

/// \brief \a config as TOML: every table and key, each key after a comment with its meaning,
/// kind, range and unit. parseDaemonConfig() reads it back as \a config (when \a config is
/// valid); printDaemonConfig(DaemonConfig{}) is config/divsd.toml.
[[nodiscard]] std::string printDaemonConfig(const DaemonConfig& config);

/// \brief Checks every range and the cross-field rules (frame size against divs.d and
/// divs.downscale, e < d, ground_bins > e, long press > debounce, deadman ≥ two loop periods,
/// camera_stale ≥ two frame periods, LED not on the button's line, autostart route name, …).
/// \return std::nullopt when valid, else one sentence starting with the first key it names.
[[nodiscard]] std::optional<std::string> validate(const DaemonConfig& config);

/// \brief Selected frames to preallocate for one route: ⌈max_route_length_m / divs.q⌉ + 1.
[[nodiscard]] std::size_t routeCapacityFrames(const DaemonConfig& config);

/// \brief The V4L2 backend's settings for [camera] (kAuto: GREY, YUYV, MJPG in that order).
[[nodiscard]] hw::V4l2CameraConfig v4l2CameraConfig(const CameraConfig& camera);
/// \brief The motor-controller link's settings for [can].
[[nodiscard]] hw::MotorControllerConfig motorControllerConfig(const CanConfig& can);
/// \brief The debouncer's timing for [button].
[[nodiscard]] hw::DebounceConfig debounceConfig(const ButtonConfig& button);
/// \brief The GPIO button backend's settings for \a button: the line by name (searched on
/// every chip) or chip + offset.
[[nodiscard]] hw::GpioButtonConfig gpioButtonConfig(const ButtonConfig& button);

[[nodiscard]] std::string_view toString(CameraFormat value);
[[nodiscard]] std::string_view toString(RecoveryMode value);
[[nodiscard]] std::string_view toString(LogLevel value);

}  // namespace divsnav::daemon
