#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "divsnav/hardware/button.h"
#include "divsnav/hardware/camera.h"
#include "divsnav/hardware/can_bus.h"
#include "divsnav/hardware/clock.h"
#include "divsnav/hardware/debouncer.h"
#include "divsnav/msg/geometry.h"
#include "divsnav/sim/live_clock.h"
#include "divsnav/sim/scenario.h"

namespace divsnav::sim {

/// \brief A fault the live robot can be told to show for a while (`divsctl sim fault KIND`).
enum class LiveFault : std::uint8_t {
  kCameraStale,    ///< the camera delivers no frames
  kCameraBlank,    ///< the camera delivers black frames (lens cap)
  kOdometryStale,  ///< the firmware's encoder reports are lost (heartbeats go on)
  kHeartbeatLost,  ///< nothing the firmware sends arrives (it still obeys set-points and its
                   ///< deadman still stops the wheels when they stop coming)
  kBusOff,         ///< the host's CAN controller goes bus-off, then restarts
  kCount,          ///< number of kinds (not a fault)
};

/// \brief The divsctl name of \a fault: "camera_stale", "camera_blank", "odometry_stale",
/// "heartbeat_lost", "bus_off".
[[nodiscard]] const char* toString(LiveFault fault);
/// \brief The fault named \a name (toString()'s names), or std::nullopt.
[[nodiscard]] std::optional<LiveFault> parseLiveFault(std::string_view name);

/// \brief Ground truth of the live robot (`status --json`'s `sim`), measured as divs-sim
/// measures it: the true pose against the true path of the last teach.
struct LiveTruth {
  std::int64_t timestamp_ns = 0;     ///< simulated time of this truth (LiveClock), ns
  double lateral_error_m = 0.0;      ///< signed distance to the taught path, + = left
  double heading_error_deg = 0.0;    ///< true heading minus the taught heading there, degrees
  double along_track_error_m = 0.0;  ///< arc position minus the taught length: + = beyond the
                                     ///< taught end, −(distance to go) on the way
  double taught_length_m = 0.0;      ///< true length of the taught path, metres
  bool have_taught_path = false;     ///< a teach has set off (errors are 0 without one)
  bool teaching = false;             ///< setTeaching(true) is in force
  bool operator_done = false;        ///< the operator reached the route's end (this teach)
  bool moving = false;               ///< a wheel turns (faster than 1e-3 rad/s)
  std::uint32_t active_faults = 0;   ///< bit (1 << LiveFault) per fault in force
  msg::Pose2 pose;                   ///< true pose, world frame
  msg::Pose2 taught_start;           ///< true pose where the last teach set off, world frame
};

/// \brief Choices beyond the scenario.
struct LiveRobotOptions {
  /// Debouncing and press classification of the simulated button (the daemon's settings;
  /// pressButton() holds 0.2 s or 2.5 s, so any long-press threshold in between works).
  hw::DebounceConfig button{20'000'000, 2'000'000'000};
  /// The CPU the world thread runs on (-1: any). `divsd --sim` puts the world and the daemon's
  /// time-critical threads on one CPU: a host that stops that CPU for a while (a virtual
  /// machine's vCPU descheduled for tens of milliseconds) then stops the world with them, and
  /// simulated time, bound to the world, does not run on without them — at K × wall speed such
  /// a pause would otherwise look K times longer to the daemon's staleness checks than it was.
  int world_cpu = -1;
};

/// \brief Counters of the live robot (monotonic; any thread, each field read atomically).
struct LiveRobotStats {
  std::uint64_t ticks = 0;                ///< world steps done
  std::uint64_t frames_rendered = 0;      ///< camera frames delivered (blank ones included)
  std::uint64_t frames_dropped = 0;       ///< frame times with no free buffer (reader slow)
  std::uint64_t can_to_host = 0;          ///< frames handed to the bus reader
  std::uint64_t can_to_host_dropped = 0;  ///< lost: reader's ring full, bus inactive, faults
  std::uint64_t can_from_host = 0;        ///< frames the daemon wrote that reached the firmware
  std::uint64_t host_setpoints_overridden = 0;  ///< daemon set-points ignored while teaching
  std::uint64_t operator_setpoints = 0;         ///< set-points the simulated operator sent
  std::uint64_t button_presses = 0;             ///< debounced presses delivered
};

/// \brief The simulated robot `divsd --sim SCENARIO.toml [--sim-speed K]` runs on: the
/// scenario's world, the virtual Yamabico with the firmware model (VirtualRobot), the
/// renderer and the teach operator of divs-sim, stepped on a world thread of its own at K ×
/// wall speed, behind hw::Clock, hw::Camera, hw::CanBus and hw::Button backends that the
/// daemon's threads use concurrently, as they use V4L2, SocketCAN and libgpiod on the robot.
///
/// The world thread. Every world step (the physics period rounded to whole periods of at
/// least 1 ms) it hands the firmware the frames the daemon wrote whose write time has come,
/// runs the physics and the firmware, delivers the firmware's frames (stamped with their
/// simulated send time), runs the teach operator every 10 ms while teaching, records the
/// taught true path, debounces the button and renders a camera frame at the true pose when a
/// frame time (the scenario's fps) has come. It wakes every 1 ms of wall time (at least every
/// world step, at most every 10 ms of simulated time, so that no data is more than that old
/// for the daemon's staleness checks), runs the steps whose end time has come, and sleeps
/// until the next wake on absolute deadlines (no drift). Simulated time is the LiveClock's; see
/// there what happens when the world cannot keep up. Rendering uses the scenario's teach conditions
/// while teaching and before the first teach, its replay conditions otherwise. The physics is the
/// teach robot's throughout (scenario [robot]; the replay wheel errors of [replay] are not applied:
/// one robot).
///
/// The backends (clock(), camera(), bus(), button()), real-time safe after configure():
/// - Camera: one reader thread. configure() allocates a fixed pool of kCameraBuffers frame
///   buffers; read(frame, timeout_ms) waits (timeout in simulated ms; < 0: no limit) until the
///   world has rendered the next frame into a free buffer; the frame stays valid until the next
///   read() or deactivate(), as with V4L2. A frame time with no free buffer (the reader holds
///   one and kCameraBuffers − 1 wait) is dropped: sequence numbers then skip, as V4L2's do.
///   timestamp_ns is the simulated time of the world step the frame was rendered at.
/// - CAN bus: like SocketCanBus, one thread read()s (waiting, simulated-ms timeout) while
///   another write()s (never blocks). Written frames are stamped with nowNs() and reach the
///   firmware at the first world step ending at or after that; the daemon's own frames never
///   come back. read() delivers the firmware's frames and the simulated operator's
///   SET_WHEEL_VELOCITY frames (another commander on the bus), stamped with their simulated
///   send time, and error frames (hw::CanFrame::error, id = CAN_ERR_* class bits).
/// - Button: one reader thread; read() waits (simulated-ms timeout) for a debounced press.
/// - Lifecycle as hw::Lifecycle; frames and presses are delivered only while active (earlier
///   ones are lost, as on a bus with no listener); lifecycle calls never run concurrently with
///   read()/write() of the same backend.
/// Blocked readers sleep on a futex that the world wakes right after its hand-over (a
/// wake-up: tens of µs on an idle machine); a reader is never polled. Use finite timeouts: a
/// read with no limit (< 0) on a stopped robot never returns. Stop the threads using the
/// backends before destroying the robot.
///
/// Teaching. setTeaching(true) (the daemon entered `teaching`) makes the simulated operator
/// start from the current true pose at the next 10 ms operator tick: it turns in place when the
/// scenario says so, then drives the scenario's route, laid out from that pose, at the teach
/// speed and stops at its end (operator_done from then on, zero set-points every 10 ms). The
/// taught true path is recorded from the moment it sets off. While teaching the operator's
/// remote has priority at the motor controller: the daemon's SET_WHEEL_VELOCITY frames are
/// received (and counted) but not obeyed; its other commands (ESTOP, …) are. setTeaching(false)
/// makes the operator let go (one zero set-point) and the daemon's set-points count again.
/// The route is laid out from where the robot stands: the first teach starts at the route
/// start; to teach the scenario's route again later, place(0, 0) first.
///
/// Faults (injectFault) act from the world step at the call's time for the given simulated
/// duration, then end: camera_stale — no frames; camera_blank — black frames; odometry_stale —
/// ENCODER_POSITIONS/ENCODER_VELOCITIES are lost (the firmware's sample counter runs on, so
/// the receiver sees a gap), heartbeats go on; heartbeat_lost — every frame of the firmware is
/// lost (it still receives; its deadman stops the wheels if set-points stop); bus_off — an
/// error frame with CAN_ERR_BUSOFF, then write() fails (kError, lastWriteError() ends "bus-off")
/// and nothing is delivered either way (the firmware no longer hears the daemon, so its
/// deadman stops the wheels; the operator, on the motor controller, still drives it), then an
/// error frame with CAN_ERR_RESTARTED and traffic resumes. Injecting a fault in force again
/// sets its new end; a duration ≤ 0 ends it.
///
/// Thread safety: the control calls (pressButton, injectFault, place, setTeaching, truth,
/// stats) from any threads (serialised by a mutex of their own that the world thread never
/// takes: requests reach it through a lock-free ring). Nothing the world thread or the
/// backends do after start() allocates, locks a mutex or logs.
///
/// State machine: created (clock running, world not) →start()→ running →stop()→ stopped
/// (final; the destructor stops). Control calls are refused (a sentence, or false) unless
/// running.
class LiveRobot {
 public:
  static constexpr int kCameraBuffers = 4;
  /// \brief The operator's and the truth's period, simulated seconds (divs-sim's control tick).
  static constexpr double kOperatorPeriod_s = 0.01;

  /// \brief Builds the world, the renderers (teach and replay conditions) and the robot at the
  /// route start (the world origin, heading +x); starts the clock, not the world.
  /// \param[in] speed K, simulated seconds per wall second, in [0.1, 1000].
  /// \param[out] error one line on failure (bad speed, scenario the renderer refuses).
  /// \return the robot, or nullptr.
  /// \brief The world thread's name (what `top -H` and /proc/PID/task/TID/comm show).
  static constexpr const char* kWorldThreadName = "divs-sim-world";

  [[nodiscard]] static std::unique_ptr<LiveRobot> create(const Scenario& scenario, double speed,
                                                         std::string* error,
                                                         const LiveRobotOptions& options = {});
  ~LiveRobot();
  LiveRobot(const LiveRobot&) = delete;
  LiveRobot& operator=(const LiveRobot&) = delete;

  /// \brief Starts the world thread. \return why not (already started, stopped, no thread).
  [[nodiscard]] std::optional<std::string> start();
  /// \brief Stops and joins the world thread (idempotent). Readers then time out as usual.
  void stop();
  [[nodiscard]] bool running() const;

  /// \brief The scenario the robot was created from.
  [[nodiscard]] const Scenario& scenario() const;
  [[nodiscard]] LiveClock& clock();
  [[nodiscard]] hw::Camera& camera();
  [[nodiscard]] hw::CanBus& bus();
  [[nodiscard]] hw::Button& button();

  /// \brief Presses the button now for 0.2 s (short) or 2.5 s (\a long_press) of simulated
  /// time. \return false when not running or the previous press has not ended (+ settling).
  bool pressButton(bool long_press);
  /// \brief Shows \a fault from now for \a duration_s simulated seconds (see the class).
  /// \return why not: not running, duration not finite.
  std::optional<std::string> injectFault(LiveFault fault, double duration_s);
  /// \brief Puts the robot \a lateral_m to the left of and turned \a heading_deg (+ = left)
  /// from the last teach's true start pose (before a replay). Waits for the world's answer
  /// (≤ about 1 ms of wall time plus one world step).
  /// \return why not: not running, teaching, nothing taught yet, the robot moves, bad values.
  std::optional<std::string> place(double heading_deg, double lateral_m);
  /// \brief The daemon's mode is (\a teaching) or is no longer teaching (see the class).
  /// \return why not: not running.
  std::optional<std::string> setTeaching(bool teaching);
  /// \brief The latest ground truth (updated every kOperatorPeriod_s of simulated time).
  [[nodiscard]] LiveTruth truth() const;
  [[nodiscard]] LiveRobotStats stats() const;
  /// \brief Simulated time lost to a world that could not keep up (LiveClock::holdBackNs()).
  [[nodiscard]] std::int64_t holdBackNs() const;

 private:
  struct State;
  explicit LiveRobot(std::unique_ptr<State> state);
  void run();

  std::unique_ptr<State> state_;
};

}  // namespace divsnav::sim
