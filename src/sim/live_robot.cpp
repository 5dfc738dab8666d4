#include "divsnav/sim/live_robot.h"

#include <linux/can/error.h>
#include <pthread.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

#include "divsnav/common/clock.h"
#include "divsnav/common/cpu_affinity.h"
#include "divsnav/common/thread_start.h"
#include "divsnav/core/units.h"
#include "divsnav/hardware/motor_controller_receiver.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "divsnav/nav/nav_types.h"
#include "divsnav/pipeline/latest_slot.h"
#include "divsnav/pipeline/spsc_ring.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/renderer.h"
#include "divsnav/sim/robot_model.h"
#include "divsnav/sim/sim_can_bus.h"
#include "divsnav_can.h"
#include "live_devices.h"
#include "operator.h"
#include "path_projector.h"

namespace divsnav::sim {

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kOperatorPeriodNs = 10'000'000;
constexpr std::int64_t kMinWakeWallNs = 1'000'000;  // the world wakes at most every 1 ms wall
constexpr std::int64_t kMaxWakeNs = 10'000'000;  // … and at least every 10 ms of simulated time
constexpr std::int64_t kMinLeadNs = 20'000'000;  // the clock's lead over the world, at least
constexpr std::int64_t kShortPressNs = 200'000'000;
constexpr std::int64_t kLongPressNs = 2'500'000'000;
constexpr double kPathSpacing_m = 0.005;  // a taught-path point every 5 mm, as divs-sim
constexpr std::size_t kFaultCount = static_cast<std::size_t>(LiveFault::kCount);

constexpr std::array<const char*, kFaultCount> kFaultNames = {
    "camera_stale", "camera_blank", "odometry_stale", "heartbeat_lost", "bus_off"};

/// A control call for the world thread.
struct Request {
  enum class Kind : std::uint8_t { kPress, kFault, kPlace, kTeach };
  Kind kind = Kind::kPress;
  bool flag = false;  ///< kTeach: teaching
  LiveFault fault = LiveFault::kCameraStale;
  std::int64_t at_ns = 0;        ///< simulated time of the call
  std::int64_t duration_ns = 0;  ///< kPress, kFault
  double heading_rad = 0.0;      ///< kPlace
  double lateral_m = 0.0;        ///< kPlace
  std::uint64_t id = 0;          ///< kPlace: the reply's
};

enum class PlaceReply : std::uint8_t { kOk, kTeaching, kNothingTaught, kMoving };

bool stopped(const VirtualRobot& robot) {
  const firmware::WheelPair w = robot.firmware().wheelVelocity();
  return std::abs(w.left) < 1e-3 && std::abs(w.right) < 1e-3;
}

bool isCommand(const hw::CanFrame& frame, std::uint8_t node, std::uint32_t command) {
  return !frame.error && !frame.extended && frame.id <= 0x7FF &&
         divsnav_can_node_of(frame.id) == node && divsnav_can_command_of(frame.id) == command;
}

void sleepUntilWall(std::int64_t wall_ns) {
  const timespec deadline{static_cast<time_t>(wall_ns / kNsPerS),
                          static_cast<long>(wall_ns % kNsPerS)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

/// A relaxed counter one thread bumps and any thread reads.
struct Counter {
  std::atomic<std::uint64_t> value{0};
  void add(std::uint64_t n = 1) {
    value.store(value.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t get() const { return value.load(std::memory_order_relaxed); }
};

}  // namespace

const char* toString(LiveFault fault) {
  const auto i = static_cast<std::size_t>(fault);
  return i < kFaultCount ? kFaultNames[i] : "unknown";
}

std::optional<LiveFault> parseLiveFault(std::string_view name) {
  for (std::size_t i = 0; i < kFaultCount; ++i) {
    if (name == kFaultNames[i]) {
      return static_cast<LiveFault>(i);
    }
  }
  return std::nullopt;
}

/// Everything the robot is: the backends and their shared parts, the control side, and the
/// world thread's own state (touched by that thread only once it runs).
struct LiveRobot::State {
  /// The operator's remote on the motor controller: a hw::CanBus that WheelCommandSender
  /// writes into, handing each frame to the firmware and (as another commander on the bus)
  /// to the host. World thread only.
  class OperatorPort final : public hw::CanBus {
   public:
    explicit OperatorPort(State& state) : state_(state) {}
    hw::Status configure() override { return hw::Status::kOk; }
    hw::Status activate() override { return hw::Status::kOk; }
    hw::Status read(hw::CanFrame&, int) override { return hw::Status::kTimeout; }
    hw::Status write(const hw::CanFrame& frame) override {
      state_.operatorFrame(frame);
      return hw::Status::kOk;
    }
    hw::Status deactivate() override { return hw::Status::kOk; }
    void cleanup() override {}
    const std::string& lastError() const override { return error_; }

   private:
    State& state_;
    std::string error_;
  };

  State(const Scenario& s, double speed, const LiveRobotOptions& o)
      : scenario(s),
        options(o),
        clock(speed),
        bus(clock, can),
        camera(clock, cam, s.camera.width, s.camera.height),
        button(clock, btn),
        robot(s.robot, firmware::FirmwareModelConfig{}, &inner),
        operator_port(*this),
        operator_sender(operator_port, hw::MotorControllerConfig{}, s.robot.geometry),
        op(s, msg::Pose2{}),
        projector(taught_path, taught_arc),
        debouncer(o.button) {}

  // Called by the world thread.
  void tick();
  void handleRequest(const Request& r, std::int64_t t_ns);
  void startFault(LiveFault fault, std::int64_t t_ns);
  void endFault(LiveFault fault, std::int64_t t_ns);
  void operatorTick(std::int64_t t_ns);
  void publishTruth(std::int64_t t_ns);
  void renderFrame(std::int64_t t_ns);
  void buttonTick(std::int64_t t_ns);
  void operatorFrame(const hw::CanFrame& frame);
  void deliverToHost(const hw::CanFrame& frame, bool error_frame = false);
  [[nodiscard]] bool faultActive(LiveFault f) const {
    return (active_faults & (1u << static_cast<unsigned>(f))) != 0;
  }

  const Scenario scenario;
  const LiveRobotOptions options;
  LiveClock clock;

  // Shared with the backends.
  live::CanShared can;
  live::CameraShared cam;
  live::ButtonShared btn;
  live::LiveCanBus bus;
  live::LiveCamera camera;
  live::LiveButton button;

  // Control side (control_mutex serialises the producers of `requests` and the truth reader).
  mutable std::mutex control_mutex;
  pipeline::SpscRing<Request, 64> requests;  ///< control → world
  std::uint64_t next_request_id = 1;
  std::int64_t button_free_at_ns = 0;
  std::atomic<std::uint64_t> reply_id{0};
  std::atomic<PlaceReply> reply{PlaceReply::kOk};
  live::WaitWord reply_word;
  mutable pipeline::LatestSlot<LiveTruth> truth_slot;  ///< world → control
  mutable LiveTruth truth_cache;
  enum class Phase : std::uint8_t { kCreated, kRunning, kStopped };
  std::atomic<Phase> phase{Phase::kCreated};
  std::atomic<bool> stop_requested{false};
  std::thread thread;

  // Counters (world thread writes).
  Counter ticks, frames_rendered, frames_dropped, can_to_host, can_to_host_dropped, can_from_host,
      host_setpoints_overridden, operator_setpoints, button_presses;

  // World thread.
  SimCanBus inner;  ///< between the world's host side and the firmware (one thread)
  VirtualRobot robot;
  Renderer teach_renderer;
  Renderer replay_renderer;
  OperatorPort operator_port;
  hw::WheelCommandSender operator_sender;
  Operator op;
  std::vector<msg::Pose2> taught_path;
  std::vector<double> taught_arc;
  PathProjector projector;
  hw::Debouncer debouncer;
  std::uint8_t node_id = hw::MotorControllerConfig{}.node_id;

  std::int64_t base_ns = 0;   ///< world time at start (robot time 0)
  std::int64_t world_ns = 0;  ///< end of the last step
  std::int64_t tick_ns = 0;
  std::int64_t wake_ns = 0;
  std::int64_t lead_ns = 0;
  std::int64_t next_operator_ns = 0;
  std::int64_t frame_period_ns = 0;
  std::int64_t next_frame_ns = 0;
  std::uint64_t frame_sequence = 0;
  std::uint32_t camera_activations_seen = 0;
  bool pushed_can = false;  ///< frames handed to the host this step (one notify per step)

  bool have_held_frame = false;
  hw::CanFrame held_frame;
  bool have_held_request = false;
  Request held_request;

  bool teaching = false;
  bool operator_started = false;
  bool operator_done = false;
  bool have_taught = false;
  msg::Pose2 taught_start;

  std::uint32_t active_faults = 0;
  std::array<std::int64_t, kFaultCount> fault_end_ns{};

  bool press_pending = false;
  bool press_released = false;
  std::int64_t release_at_ns = 0;
};

// --- World thread ---------------------------------------------------------------------------

void LiveRobot::State::deliverToHost(const hw::CanFrame& frame, bool error_frame) {
  if (!can.active.load(std::memory_order_acquire) ||
      (!error_frame && can.bus_off.load(std::memory_order_relaxed))) {
    can_to_host_dropped.add();
    return;
  }
  if (!can.to_host.tryPush(frame)) {
    can_to_host_dropped.add();
    return;
  }
  can_to_host.add();
  pushed_can = true;
}

void LiveRobot::State::operatorFrame(const hw::CanFrame& frame) {
  // The remote sits at the motor controller: the firmware hears it even when the host's
  // controller is off the bus.
  (void)inner.write(frame);
  operator_setpoints.add();
  hw::CanFrame seen = frame;
  seen.timestamp_ns = world_ns;
  deliverToHost(seen);
}

void LiveRobot::State::startFault(LiveFault fault, std::int64_t t_ns) {
  active_faults |= 1u << static_cast<unsigned>(fault);
  if (fault == LiveFault::kBusOff) {
    hw::CanFrame error;
    error.error = true;
    error.id = CAN_ERR_BUSOFF;
    error.dlc = 8;
    error.timestamp_ns = t_ns;
    deliverToHost(error, true);
    can.bus_off.store(true, std::memory_order_release);
  }
}

void LiveRobot::State::endFault(LiveFault fault, std::int64_t t_ns) {
  active_faults &= ~(1u << static_cast<unsigned>(fault));
  if (fault == LiveFault::kBusOff) {
    can.bus_off.store(false, std::memory_order_release);
    hw::CanFrame restarted;
    restarted.error = true;
    restarted.id = CAN_ERR_RESTARTED;
    restarted.dlc = 8;
    restarted.timestamp_ns = t_ns;
    deliverToHost(restarted, true);
  }
}

void LiveRobot::State::handleRequest(const Request& r, std::int64_t t_ns) {
  switch (r.kind) {
    case Request::Kind::kPress:
      if (!press_pending) {
        // Never before the time the debouncer has already seen (the world may be a step
        // ahead of the caller's clock reading).
        const std::int64_t at = std::max(r.at_ns, t_ns);
        (void)debouncer.poll(at);
        (void)debouncer.edge(true, at);
        press_pending = true;
        press_released = false;
        release_at_ns = at + r.duration_ns;
      }
      break;
    case Request::Kind::kFault: {
      const auto i = static_cast<std::size_t>(r.fault);
      fault_end_ns[i] = r.at_ns + std::max<std::int64_t>(r.duration_ns, 0);
      if (!faultActive(r.fault) && fault_end_ns[i] > t_ns) {
        startFault(r.fault, t_ns);
      }
      break;
    }
    case Request::Kind::kPlace: {
      PlaceReply answer = PlaceReply::kOk;
      if (teaching) {
        answer = PlaceReply::kTeaching;
      } else if (!have_taught) {
        answer = PlaceReply::kNothingTaught;
      } else if (!stopped(robot)) {
        answer = PlaceReply::kMoving;
      } else {
        robot.place(nav::compose(taught_start, msg::Pose2{0.0, r.lateral_m, r.heading_rad}));
        publishTruth(t_ns);
      }
      reply.store(answer, std::memory_order_relaxed);
      reply_id.store(r.id, std::memory_order_release);
      reply_word.notify();
      break;
    }
    case Request::Kind::kTeach:
      if (r.flag) {
        op.restart(robot.pose());
        teaching = true;
        operator_started = false;
        operator_done = false;
        have_taught = false;
        taught_path.clear();
        taught_arc.clear();
      } else if (teaching) {
        teaching = false;
        (void)operator_sender.send(
            msg::VelocityCommand{world_ns, msg::Twist{}, msg::CommandSource::kOperator}, world_ns);
      }
      publishTruth(t_ns);
      break;
  }
}

void LiveRobot::State::operatorTick(std::int64_t t_ns) {
  const msg::Pose2 pose = robot.pose();
  if (teaching) {
    const msg::Twist command = op.command(pose);
    if (!operator_started && command.linear_mps > 0.0) {
      // The taught path starts when the robot sets off along the route (after any turn).
      operator_started = true;
      have_taught = true;
      taught_start = pose;
    }
    (void)operator_sender.send(msg::VelocityCommand{t_ns, command, msg::CommandSource::kOperator},
                               t_ns);
    if (operator_started && taught_path.size() < taught_path.capacity() &&
        (taught_path.empty() || std::hypot(pose.x_m - taught_path.back().x_m,
                                           pose.y_m - taught_path.back().y_m) > kPathSpacing_m)) {
      taught_arc.push_back(taught_path.empty()
                               ? 0.0
                               : taught_arc.back() + std::hypot(pose.x_m - taught_path.back().x_m,
                                                                pose.y_m - taught_path.back().y_m));
      taught_path.push_back(pose);
    }
    if (op.done() && stopped(robot)) {
      operator_done = true;
    }
  }
  publishTruth(t_ns);
}

void LiveRobot::State::publishTruth(std::int64_t t_ns) {
  LiveTruth t;
  t.timestamp_ns = t_ns;
  t.pose = robot.pose();
  t.have_taught_path = have_taught;
  t.teaching = teaching;
  t.operator_done = operator_done;
  t.moving = !stopped(robot);
  t.active_faults = active_faults;
  t.taught_start = taught_start;
  if (taught_path.size() >= 2) {
    const PathProjector::Projection p = projector.project(t.pose);
    t.taught_length_m = taught_arc.back();
    t.lateral_error_m = p.lateral_m;
    t.heading_error_deg = nav::wrapAngle(t.pose.theta_rad - p.on_path.theta_rad) * core::kDegPerRad;
    t.along_track_error_m = p.along_m - t.taught_length_m;
  }
  truth_slot.write(t);
}

void LiveRobot::State::renderFrame(std::int64_t t_ns) {
  const std::uint64_t sequence = frame_sequence++;
  // Claim a free buffer, then look whether the stream still runs: deactivate() stores
  // streaming before it lets the reader go, so a claimed buffer is never one it hands out.
  std::size_t claimed = live::kCameraBuffers;
  for (std::size_t i = 0; i < live::kCameraBuffers; ++i) {
    live::BufferState expected = live::BufferState::kFree;
    if (cam.state[i].compare_exchange_strong(expected, live::BufferState::kFilling,
                                             std::memory_order_acquire)) {
      claimed = i;
      break;
    }
  }
  if (claimed == live::kCameraBuffers) {
    frames_dropped.add();
    return;
  }
  if (!cam.streaming.load(std::memory_order_seq_cst)) {
    cam.state[claimed].store(live::BufferState::kFree, std::memory_order_release);
    return;
  }
  const std::size_t bytes =
      static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height);
  std::uint8_t* pixels = cam.buffer(claimed);
  bool ok = true;
  if (faultActive(LiveFault::kCameraBlank)) {
    std::fill(pixels, pixels + bytes, std::uint8_t{0});
  } else {
    Renderer& renderer = teaching || !have_taught ? teach_renderer : replay_renderer;
    ok = renderer.render(robot.pose(), static_cast<double>(t_ns - base_ns) * 1e-9,
                         std::span<std::uint8_t>(pixels, bytes));
  }
  if (!ok) {
    cam.state[claimed].store(live::BufferState::kFree, std::memory_order_release);
    frames_dropped.add();
    return;
  }
  cam.state[claimed].store(live::BufferState::kQueued, std::memory_order_relaxed);
  // Never full: it holds at most the buffers not free, and there are as many slots.
  (void)cam.frames.tryPush(live::FrameSlot{static_cast<std::uint32_t>(claimed), t_ns, sequence});
  frames_rendered.add();
  cam.word.notify();
}

void LiveRobot::State::buttonTick(std::int64_t t_ns) {
  if (!press_pending) {
    return;
  }
  std::optional<hw::ButtonEvent> event;
  if (!press_released && t_ns >= release_at_ns) {
    event = debouncer.poll(release_at_ns);
    if (!event) {
      event = debouncer.edge(false, release_at_ns);
    }
    press_released = true;
  }
  if (!event) {
    event = debouncer.poll(t_ns);
  }
  if (event) {
    press_pending = false;
    if (btn.active.load(std::memory_order_acquire) && btn.presses.tryPush(*event)) {
      button_presses.add();
      btn.word.notify();
    }
  }
}

void LiveRobot::State::tick() {
  const std::int64_t t0 = world_ns;
  const std::int64_t t1 = t0 + tick_ns;

  // Control calls whose time has come act at the start of this step.
  for (;;) {
    if (!have_held_request) {
      have_held_request = requests.tryPop(held_request);
      if (!have_held_request) {
        break;
      }
    }
    if (held_request.at_ns > t1) {
      break;
    }
    have_held_request = false;
    handleRequest(held_request, t0);
  }
  for (std::size_t i = 0; i < kFaultCount; ++i) {
    const auto f = static_cast<LiveFault>(i);
    if (faultActive(f) && fault_end_ns[i] <= t0) {
      endFault(f, t0);
    }
  }

  // What the daemon wrote up to the end of this step reaches the firmware now.
  const bool bus_off = faultActive(LiveFault::kBusOff);
  for (;;) {
    if (!have_held_frame) {
      have_held_frame = can.from_host.tryPop(held_frame);
      if (!have_held_frame) {
        break;
      }
    }
    if (held_frame.timestamp_ns > t1) {
      break;
    }
    have_held_frame = false;
    if (bus_off) {
      continue;  // its controller is off the bus: nothing goes out
    }
    if (teaching && isCommand(held_frame, node_id, DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY)) {
      host_setpoints_overridden.add();  // the operator's remote has priority
      continue;
    }
    if (inner.write(held_frame) == hw::Status::kOk) {
      can_from_host.add();
    }
  }

  robot.step(static_cast<double>(tick_ns) * 1e-9);
  world_ns = t1;
  ticks.add();
  clock.publishWorld(t1);

  // What the firmware sent during the step.
  hw::CanFrame frame;
  const bool silent = faultActive(LiveFault::kHeartbeatLost);
  const bool no_encoders = faultActive(LiveFault::kOdometryStale);
  while (inner.read(frame, 0) == hw::Status::kOk) {
    if (silent ||
        (no_encoders && (isCommand(frame, node_id, DIVSNAV_CAN_CMD_ENCODER_POSITIONS) ||
                         isCommand(frame, node_id, DIVSNAV_CAN_CMD_ENCODER_VELOCITIES)))) {
      can_to_host_dropped.add();
      continue;
    }
    frame.timestamp_ns = base_ns + frame.timestamp_ns;
    deliverToHost(frame);
  }

  if (t1 >= next_operator_ns) {
    next_operator_ns += kOperatorPeriodNs;
    operatorTick(t1);
  }
  buttonTick(t1);

  if (cam.streaming.load(std::memory_order_acquire)) {
    const std::uint32_t activations = cam.activations.load(std::memory_order_relaxed);
    if (activations != camera_activations_seen) {
      camera_activations_seen = activations;
      next_frame_ns = t1;  // a new stream starts with a frame now
    }
    if (t1 >= next_frame_ns) {
      next_frame_ns += frame_period_ns;
      if (next_frame_ns <= t1) {
        next_frame_ns = t1 + frame_period_ns;  // fell behind: keep the cadence from here
      }
      if (!faultActive(LiveFault::kCameraStale)) {
        renderFrame(t1);
      }
    }
  }

  if (pushed_can) {
    pushed_can = false;
    can.to_host_word.notify();
  }
}

// --- LiveRobot ------------------------------------------------------------------------------

std::unique_ptr<LiveRobot> LiveRobot::create(const Scenario& scenario, double speed,
                                             std::string* error, const LiveRobotOptions& options) {
  if (!(speed >= 0.1 && speed <= 1000.0)) {
    *error = "sim speed must be in [0.1, 1000]";
    return nullptr;
  }
  if (!(scenario.camera_fps > 0.0 && scenario.camera_fps <= 1000.0)) {
    *error = "the scenario's camera fps must be in (0, 1000]";
    return nullptr;
  }
  if (auto e = scenario.robot.validate()) {
    *error = *e;
    return nullptr;
  }
  if (scenario.route.empty() || routeLength_m(scenario.route) <= 0.0) {
    *error = "the scenario has no route";
    return nullptr;
  }
  if (options.button.settle_ns < 0 || options.button.long_press_ns <= 0) {
    *error = "button settle time must be >= 0 and long-press duration > 0";
    return nullptr;
  }
  std::optional<World> world = ClosedLoop::makeWorld(scenario, error);
  if (!world) {
    return nullptr;
  }
  auto state = std::make_unique<State>(scenario, speed, options);
  if (!state->teach_renderer.configure(*world, scenario.camera, scenario.teach_conditions, error) ||
      !state->replay_renderer.configure(*world, scenario.camera, scenario.replay_conditions,
                                        error)) {
    return nullptr;
  }
  if (state->inner.configure() != hw::Status::kOk || state->inner.activate() != hw::Status::kOk) {
    *error = "sim CAN bus: " + state->inner.lastError();
    return nullptr;
  }
  const std::size_t path_points =
      static_cast<std::size_t>(routeLength_m(scenario.route) * 3.0 / kPathSpacing_m) + 1024;
  state->taught_path.reserve(path_points);
  state->taught_arc.reserve(path_points);

  State& s = *state;
  const std::int64_t physics_ns =
      static_cast<std::int64_t>(std::llround(1e9 / scenario.robot.physics_rate_hz));
  s.tick_ns = physics_ns * std::max<std::int64_t>(1, (1'000'000 + physics_ns - 1) / physics_ns);
  // Wake every 1 ms of wall time, but never let more than 10 ms of simulated time pile up
  // between wakes (data the daemon sees would be that old: its staleness checks are in
  // simulated time).
  const std::int64_t max_wake_ticks = std::max<std::int64_t>(1, kMaxWakeNs / s.tick_ns);
  const auto wake_ticks = std::clamp<std::int64_t>(
      std::llround(speed * static_cast<double>(kMinWakeWallNs) / static_cast<double>(s.tick_ns)), 1,
      max_wake_ticks);
  s.wake_ns = wake_ticks * s.tick_ns;
  s.lead_ns = std::max(kMinLeadNs, 2 * s.wake_ns);
  s.frame_period_ns = static_cast<std::int64_t>(std::llround(1e9 / scenario.camera_fps));
  s.publishTruth(LiveClock::kStartNs);
  return std::unique_ptr<LiveRobot>(new LiveRobot(std::move(state)));
}

LiveRobot::LiveRobot(std::unique_ptr<State> state) : state_(std::move(state)) {}

LiveRobot::~LiveRobot() {
  stop();
}

std::optional<std::string> LiveRobot::start() {
  State& s = *state_;
  std::lock_guard lock(s.control_mutex);
  if (s.phase.load() != State::Phase::kCreated) {
    return std::string("the simulated robot was started already");
  }
  s.base_ns = s.clock.nowNs();
  s.world_ns = s.base_ns;
  s.next_operator_ns = s.base_ns + kOperatorPeriodNs;
  s.clock.bindWorld(s.world_ns, s.lead_ns);
  s.publishTruth(s.world_ns);
  try {
    // Named and pinned before start() returns, so that whoever looks at the threads next sees
    // the world thread as it runs.
    s.thread = common::startThread(
        [this] {
          (void)pthread_setname_np(pthread_self(), kWorldThreadName);
          if (state_->options.world_cpu >= 0) {
            (void)common::pinCurrentThread(state_->options.world_cpu);
          }
        },
        [this] { run(); });
  } catch (const std::system_error& e) {
    s.clock.unbindWorld();
    return std::string("cannot start the world thread: ") + e.what();
  }
  s.phase.store(State::Phase::kRunning);
  return std::nullopt;
}

void LiveRobot::stop() {
  State& s = *state_;
  std::lock_guard lock(s.control_mutex);
  if (s.phase.load() != State::Phase::kRunning) {
    s.phase.store(State::Phase::kStopped);
    return;
  }
  s.stop_requested.store(true);
  s.thread.join();
  s.clock.unbindWorld();
  s.phase.store(State::Phase::kStopped);
  s.reply_word.notify();
}

bool LiveRobot::running() const {
  return state_->phase.load() == State::Phase::kRunning;
}

void LiveRobot::run() {
  State& s = *state_;
  std::int64_t next_wake_ns = s.world_ns + s.wake_ns;
  while (!s.stop_requested.load(std::memory_order_relaxed)) {
    sleepUntilWall(s.clock.wallDeadlineNs(next_wake_ns));
    std::int64_t target_ns = s.clock.scaledNs(common::monotonicNowNs());
    if (target_ns - s.world_ns > s.lead_ns) {
      // Too far behind (rendering cannot keep up, the machine is busy): slew the clock back
      // to the world's bound rather than racing to catch up.
      s.clock.holdBack(s.world_ns + s.lead_ns);
      target_ns = s.world_ns + s.lead_ns;
    }
    while (s.world_ns + s.tick_ns <= target_ns &&
           !s.stop_requested.load(std::memory_order_relaxed)) {
      s.tick();
    }
    next_wake_ns = std::max(next_wake_ns + s.wake_ns, s.world_ns + s.tick_ns);
  }
}

const Scenario& LiveRobot::scenario() const {
  return state_->scenario;
}
LiveClock& LiveRobot::clock() {
  return state_->clock;
}
hw::Camera& LiveRobot::camera() {
  return state_->camera;
}
hw::CanBus& LiveRobot::bus() {
  return state_->bus;
}
hw::Button& LiveRobot::button() {
  return state_->button;
}

bool LiveRobot::pressButton(bool long_press) {
  State& s = *state_;
  std::lock_guard lock(s.control_mutex);
  const std::int64_t now = s.clock.nowNs();
  if (s.phase.load() != State::Phase::kRunning || now < s.button_free_at_ns) {
    return false;
  }
  Request r;
  r.kind = Request::Kind::kPress;
  r.at_ns = now;
  r.duration_ns = long_press ? kLongPressNs : kShortPressNs;
  if (!s.requests.tryPush(r)) {
    return false;
  }
  // Free again once the release has settled and the world has passed it.
  s.button_free_at_ns = now + r.duration_ns + s.options.button.settle_ns + 2 * s.wake_ns;
  return true;
}

std::optional<std::string> LiveRobot::injectFault(LiveFault fault, double duration_s) {
  State& s = *state_;
  if (static_cast<std::size_t>(fault) >= kFaultCount) {
    return std::string("unknown fault kind");
  }
  if (!std::isfinite(duration_s) || duration_s > 1e6) {
    return std::string("the fault duration must be a finite number of seconds");
  }
  std::lock_guard lock(s.control_mutex);
  if (s.phase.load() != State::Phase::kRunning) {
    return std::string("the simulated robot is not running");
  }
  Request r;
  r.kind = Request::Kind::kFault;
  r.fault = fault;
  r.at_ns = s.clock.nowNs();
  r.duration_ns = static_cast<std::int64_t>(std::llround(std::max(duration_s, 0.0) * 1e9));
  if (!s.requests.tryPush(r)) {
    return std::string("the simulated robot is busy: try again");
  }
  return std::nullopt;
}

std::optional<std::string> LiveRobot::place(double heading_deg, double lateral_m) {
  State& s = *state_;
  if (!std::isfinite(heading_deg) || !std::isfinite(lateral_m) || std::abs(heading_deg) > 180.0 ||
      std::abs(lateral_m) > 100.0) {
    return std::string(
        "place needs a heading in [-180, 180] degrees and a lateral offset "
        "within 100 m");
  }
  std::lock_guard lock(s.control_mutex);
  if (s.phase.load() != State::Phase::kRunning) {
    return std::string("the simulated robot is not running");
  }
  Request r;
  r.kind = Request::Kind::kPlace;
  r.at_ns = s.clock.nowNs();
  r.heading_rad = heading_deg * core::kRadPerDeg;
  r.lateral_m = lateral_m;
  r.id = s.next_request_id++;
  if (!s.requests.tryPush(r)) {
    return std::string("the simulated robot is busy: try again");
  }
  // The world answers within a wake (≤ 1 ms wall, more at K < 1) and a step.
  const std::int64_t give_up_ns =
      common::monotonicNowNs() + 2 * kNsPerS +
      static_cast<std::int64_t>(static_cast<double>(s.wake_ns) / s.clock.speed());
  while (s.reply_id.load(std::memory_order_acquire) != r.id) {
    const std::uint32_t seen = s.reply_word.epoch();
    if (s.reply_id.load(std::memory_order_acquire) == r.id) {
      break;
    }
    const std::int64_t now = common::monotonicNowNs();
    if (now >= give_up_ns) {
      return std::string("the simulated world did not answer");
    }
    s.reply_word.wait(seen, std::min(give_up_ns, now + 10'000'000));
  }
  switch (s.reply.load(std::memory_order_relaxed)) {
    case PlaceReply::kOk:
      return std::nullopt;
    case PlaceReply::kTeaching:
      return std::string("cannot place the robot while teaching");
    case PlaceReply::kNothingTaught:
      return std::string("nothing was taught yet: place is relative to the taught start");
    case PlaceReply::kMoving:
      break;
  }
  return std::string("cannot place the robot while it moves");
}

std::optional<std::string> LiveRobot::setTeaching(bool teaching) {
  State& s = *state_;
  std::lock_guard lock(s.control_mutex);
  if (s.phase.load() != State::Phase::kRunning) {
    return std::string("the simulated robot is not running");
  }
  Request r;
  r.kind = Request::Kind::kTeach;
  r.flag = teaching;
  r.at_ns = s.clock.nowNs();
  if (!s.requests.tryPush(r)) {
    return std::string("the simulated robot is busy: try again");
  }
  return std::nullopt;
}

LiveTruth LiveRobot::truth() const {
  const State& s = *state_;
  std::lock_guard lock(s.control_mutex);
  (void)s.truth_slot.read(s.truth_cache);
  return s.truth_cache;
}

LiveRobotStats LiveRobot::stats() const {
  const State& s = *state_;
  LiveRobotStats out;
  out.ticks = s.ticks.get();
  out.frames_rendered = s.frames_rendered.get();
  out.frames_dropped = s.frames_dropped.get();
  out.can_to_host = s.can_to_host.get();
  out.can_to_host_dropped = s.can_to_host_dropped.get();
  out.can_from_host = s.can_from_host.get();
  out.host_setpoints_overridden = s.host_setpoints_overridden.get();
  out.operator_setpoints = s.operator_setpoints.get();
  out.button_presses = s.button_presses.get();
  return out;
}

std::int64_t LiveRobot::holdBackNs() const {
  return state_->clock.holdBackNs();
}

}  // namespace divsnav::sim
