#include "divsnav/sim/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "divsnav/common/sequence_folder.h"
#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/frame_selector.h"
#include "divsnav/core/units.h"
#include "divsnav/hardware/odometry_receiver.h"
#include "divsnav/hardware/wheel_command_sender.h"
#include "divsnav/nav/odometry_history.h"
#include "divsnav/nav/start_view.h"
#include "divsnav/nav/teach_recorder.h"
#include "divsnav/sim/renderer.h"
#include "divsnav/sim/robot_model.h"
#include "divsnav/sim/sim_camera.h"
#include "divsnav/sim/sim_can_bus.h"
#include "operator.h"
#include "path_projector.h"

namespace divsnav::sim {

namespace {

using core::kDegPerRad;
using core::kRadPerDeg;

constexpr double kControlPeriod_s = 0.01;  // host command loop, 100 Hz
// Odometry kept for looking up a frame's capture time: 64 samples of 10 ms.
constexpr std::size_t kOdometryHistorySamples = 64;
// A frame may be this much newer than the newest encoder sample (one encoder period and a
// margin); later than that, its odometry is stale and the frame is not used.
constexpr std::int64_t kOdometryMaxHold_ns = 25'000'000;

/// The start check as divsd runs it before a replay (Supervisor): the route's start view (the
/// teach camera's at the teach's start pose) against the replay camera's view at \a start. Its
/// heading offset for the drift filter, radians (nav::startHeading_rad() with the default
/// start_check: also where divsd would refuse for a low score, as a forced start uses it).
/// A first view below min_score is followed by more, as divsd takes them: the robot stands at
/// \a start while the world moves on (people walk), and the check compares their median.
std::optional<double> startCheckHeading_rad(const Scenario& s, const World& world,
                                            const msg::Pose2& teach_start, Renderer& replay,
                                            const msg::Pose2& start, double time_s) {
  Renderer teach;
  std::string error;
  if (!teach.configure(world, s.camera, s.teach_conditions, &error)) {
    return std::nullopt;
  }
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(s.camera.width) *
                                   static_cast<std::size_t>(s.camera.height));
  const core::ImageView image{pixels.data(), s.camera.width, s.camera.height, s.camera.width};
  nav::StartView taught;
  nav::StartView current;
  if (!teach.render(teach_start, 0.0, pixels) ||
      !nav::makeStartView(image, s.camera.hfov_deg, 0, taught) ||
      !replay.render(start, time_s, pixels) ||
      !nav::makeStartView(image, s.camera.hfov_deg, 0, current)) {
    return std::nullopt;
  }
  const nav::StartCheckParams params;
  nav::StartMatch match = nav::matchStartView(taught, current, params.search_deg);
  if (nav::startCheckWantsMoreViews(match, params)) {
    // As divsd: more views while the robot stands, view_interval apart, and their median.
    std::vector<nav::StartView> seen{current};
    for (int k = 1; k < params.views; ++k) {
      if (!replay.render(start, time_s + params.view_interval_s * k, pixels) ||
          !nav::makeStartView(image, s.camera.hfov_deg, 0, current)) {
        return std::nullopt;
      }
      seen.push_back(current);
    }
    nav::StartView median;
    if (!nav::medianStartView(seen, median)) {
      return std::nullopt;
    }
    match = nav::matchStartView(taught, median, params.search_deg);
  }
  return nav::startHeading_rad(match, params);
}

/// Everything one traversal needs: the simulated parts (bus, robot with firmware, renderer,
/// camera) and the host side exactly as the daemon runs it (hw::OdometryReceiver,
/// hw::WheelCommandSender, with the nominal geometry).
struct Rig {
  SimCanBus bus;
  VirtualRobot robot;
  Renderer renderer;
  SimCamera camera;
  hw::OdometryReceiver receiver;
  hw::WheelCommandSender sender;
  nav::OdometryHistory history;
  msg::Odometry odometry;

  Rig(const Scenario& s, const RobotConfig& robot_config)
      : robot(robot_config, firmware::FirmwareModelConfig{}, &bus),
        camera(&renderer, &robot, s.camera_fps),
        receiver(bus, hw::MotorControllerConfig{}, nav::WheelOdometryConfig{s.robot.geometry}),
        sender(bus, hw::MotorControllerConfig{}, s.robot.geometry) {}

  bool setUp(const Scenario& s, const World& world, const Conditions& conditions,
             const msg::Pose2& start, std::string* error) {
    if (!renderer.configure(world, s.camera, conditions, error)) {
      return false;
    }
    if (bus.configure() != hw::Status::kOk || bus.activate() != hw::Status::kOk) {
      *error = "sim CAN bus: " + bus.lastError();
      return false;
    }
    if (camera.configure() != hw::Status::kOk || camera.activate() != hw::Status::kOk) {
      *error = "sim camera: " + camera.lastError();
      return false;
    }
    if (auto e = history.configure(kOdometryHistorySamples, kOdometryMaxHold_ns)) {
      *error = "odometry history: " + *e;
      return false;
    }
    robot.place(start);
    return true;
  }

  /// One control period: physics, then the host reads what the firmware sent.
  void advance() {
    robot.step(kControlPeriod_s);
    (void)receiver.poll(0, &history);
    odometry = receiver.latest();
  }
  /// A camera frame with the odometry at its capture time (from the history, as the daemon
  /// does); std::nullopt when the odometry there is unknown or stale.
  [[nodiscard]] std::optional<nav::FrameInput> frameInput(const hw::CameraFrame& frame) const {
    const nav::OdometryLookup lookup = history.at(frame.timestamp_ns);
    if (!lookup.valid()) {
      return std::nullopt;
    }
    return nav::makeFrameInput(frame.image, frame.timestamp_ns, lookup.odometry, frame.sequence);
  }
  [[nodiscard]] bool odometryValid() const { return receiver.samples() >= 2; }

  void send(const msg::Twist& command) {
    (void)sender.send(msg::VelocityCommand{robot.timeNs(), command, msg::CommandSource::kReplay},
                      robot.timeNs());
  }

  double timeS() const { return static_cast<double>(robot.timeNs()) * 1e-9; }
};

/// A traversal's flight log (TraversalOptions::flight_log): the records divsd's threads queue,
/// through the same queue and encoding, plus the ground truth, written after every control
/// period. Off (every call a no-op) without a file.
class SimFlightLog {
 public:
  explicit SimFlightLog(const TraversalOptions& options)
      : file_(options.flight_log),
        change_image_step_(options.change_image_every > 0 ? options.change_image_step : 0),
        queue_(options.flight_log != nullptr ? std::size_t{8} << 20 : 64) {
    queue_.setTimeOffset(options.log_time_offset_ns);
    queue_.setFrameLogging({options.thumbnail_step, options.change_image_every});
  }
  [[nodiscard]] bool on() const { return file_ != nullptr; }
  [[nodiscard]] log::FlightRecordQueue& queue() { return queue_; }
  /// The change images' step for the stages' streams (0: no change images, or no log).
  [[nodiscard]] int changeImageStep() const { return on() ? change_image_step_ : 0; }

  void mode(std::int64_t time_ns, msg::Mode from, msg::Mode to, const char* reason) {
    if (!on()) {
      return;
    }
    msg::ModeChange m;
    m.timestamp_ns = time_ns;
    m.from = from;
    m.to = to;
    std::strncpy(m.reason, reason, sizeof m.reason - 1);
    (void)queue_.push(m);
  }
  void route(std::int64_t time_ns, msg::RouteEvent::Kind kind, const std::string& name,
             const nav::Route* route) {
    if (!on()) {
      return;
    }
    msg::RouteEvent r;
    r.timestamp_ns = time_ns;
    r.kind = kind;
    std::strncpy(r.route, name.c_str(), sizeof r.route - 1);
    if (route != nullptr) {
      r.complete = true;
      r.frames = route->profileSize();
      r.length_m = route->length_m();
    }
    (void)queue_.push(r);
  }
  /// One control period: the odometry, the command and its set-point, the ground truth.
  void period(const Rig& rig, const msg::VelocityCommand& command, const msg::GroundTruth& truth) {
    if (!on()) {
      return;
    }
    (void)queue_.push(rig.odometry);
    (void)queue_.push(command);
    (void)queue_.push(rig.sender.lastSetpoint());
    (void)queue_.push(truth);
  }
  /// Writes what is queued. \param[out] error the file's failure.
  [[nodiscard]] bool flush(std::string* error) {
    std::span<const std::byte> record;
    while (on() && queue_.peek(record)) {
      if (auto e = file_->write(record)) {
        *error = "flight log: " + *e;
        return false;
      }
      queue_.pop();
    }
    return true;
  }

 private:
  log::FlightLogFile* file_;
  int change_image_step_;
  log::FlightRecordQueue queue_;
};

RobotConfig replayRobot(const Scenario& s) {
  RobotConfig r = s.robot;
  r.left_radius_error += s.replay_wheel_radius_error - 0.5 * s.replay_wheel_radius_difference;
  r.right_radius_error += s.replay_wheel_radius_error + 0.5 * s.replay_wheel_radius_difference;
  r.seed = s.robot.seed + 1000003;
  return r;
}

bool stopped(const VirtualRobot& robot) {
  const firmware::WheelPair w = robot.firmware().wheelVelocity();
  return std::abs(w.left) < 1e-3 && std::abs(w.right) < 1e-3;
}

/// Drives a teach; \a observer (may be empty) sees every camera frame with its odometry.
template <typename Observer>
std::optional<TeachResult> driveTeach(const Scenario& s, const World& world,
                                      const TraversalOptions& options, Observer&& observer,
                                      std::string* error) {
  TeachResult result;
  Rig rig(s, s.robot);
  if (!rig.setUp(s, world, s.teach_conditions, msg::Pose2{}, error)) {
    return std::nullopt;
  }
  nav::TeachRecorder recorder;
  const double length = routeLength_m(s.route);
  const std::size_t max_frames =
      static_cast<std::size_t>(length * 1.5 / s.divs.selection_distance_m) + 1000;
  if (auto e =
          recorder.configure(s.divs, s.nav, rig.camera.width(), rig.camera.height(), max_frames)) {
    *error = *e;
    return std::nullopt;
  }
  common::SequenceWriter writer;
  if (!options.save_frames_dir.empty() && !writer.open(options.save_frames_dir, error)) {
    return std::nullopt;
  }
  Operator op(s, msg::Pose2{});
  bool started = false;
  msg::Twist command;
  SimFlightLog flight(options);
  recorder.sampleChangeImage(flight.changeImageStep());
  const double timeout_s = 5.0 + 4.0 * length / s.teach_speed_mps;
  while (rig.timeS() < timeout_s) {
    rig.advance();
    const msg::Pose2 truth = rig.robot.pose();
    if (!rig.odometryValid()) {
      rig.send({});
      continue;
    }
    const msg::Odometry odo = rig.odometry;
    hw::CameraFrame frame{};
    if (rig.camera.read(frame, 0) == hw::Status::kOk) {
      ++result.frames;
      const std::optional<nav::FrameInput> input = rig.frameInput(frame);
      if (started && input) {
        const nav::TeachFrameResult r = recorder.step(*input, frame.timestamp_ns);
        if (r == nav::TeachFrameResult::kProfile || r == nav::TeachFrameResult::kVector) {
          ++result.selected_frames;
          const auto& route = recorder.route();
          const std::size_t i = route.profileSize() - 1;
          const bool vector = r == nav::TeachFrameResult::kVector;
          flight.queue().pushTeachFrame(
              input->meta.timestamp_ns, input->meta.sequence, i,
              vector ? static_cast<std::int64_t>(route.vectorCount()) - 1 : -1,
              route.profileDistance_m()[i], input->image,
              vector ? recorder.stream().changeVector() : std::span<const float>{},
              log::changeImageOf(recorder.stream()));
          const msg::Pose2 pose = route.pose(i);
          if (writer.isOpen() &&
              !writer.write(frame.image,
                            {"", route.profileTime_s()[i], route.profileDistance_m()[i], pose.x_m,
                             pose.y_m, pose.theta_rad},
                            error)) {
            return std::nullopt;
          }
        }
        observer(*input);
      }
    }
    command = op.command(truth);
    recorder.step(msg::VelocityCommand{rig.robot.timeNs(), command, msg::CommandSource::kOperator});
    if (!started && command.linear_mps > 0.0) {
      // The recording starts when the robot sets off along the route (after any turn).
      recorder.start(odo);
      result.start_pose = truth;
      started = true;
      flight.mode(rig.robot.timeNs(), msg::Mode::kIdle, msg::Mode::kTeaching, "teach start");
      flight.route(rig.robot.timeNs(), msg::RouteEvent::Kind::kTeachStarted, s.name, nullptr);
    }
    rig.send(command);
    msg::GroundTruth truth_record;
    truth_record.timestamp_ns = rig.robot.timeNs();
    truth_record.pose = truth;
    truth_record.taught_pose = truth;
    flight.period(rig, {rig.robot.timeNs(), command, msg::CommandSource::kOperator}, truth_record);
    if (!flight.flush(error)) {
      return std::nullopt;
    }
    if (started) {
      PathRow row;
      row.t_s = rig.timeS();
      row.truth = truth;
      row.odometry = odo.pose;
      row.distance_m = odo.distance_m;
      row.command = command;
      result.rows.push_back(row);
      if (result.true_path.empty() || std::hypot(truth.x_m - result.true_path.back().x_m,
                                                 truth.y_m - result.true_path.back().y_m) > 0.005) {
        result.true_path.push_back(truth);
      }
    }
    if (op.done() && stopped(rig.robot)) {
      break;
    }
  }
  if (!op.done()) {
    *error = "teach: the operator did not reach the end of the route in time";
    return std::nullopt;
  }
  result.end_time_ns = rig.robot.timeNs();
  flight.mode(result.end_time_ns, msg::Mode::kTeaching, msg::Mode::kIdle, "teach stop");
  flight.route(result.end_time_ns, msg::RouteEvent::Kind::kTeachSaved, s.name, &recorder.route());
  if (!flight.flush(error)) {
    return std::nullopt;
  }
  result.duration_s = result.rows.empty() ? 0.0 : result.rows.back().t_s - result.rows.front().t_s;
  result.true_arc_m.assign(result.true_path.size(), 0.0);
  for (std::size_t i = 1; i < result.true_path.size(); ++i) {
    result.true_arc_m[i] = result.true_arc_m[i - 1] +
                           std::hypot(result.true_path[i].x_m - result.true_path[i - 1].x_m,
                                      result.true_path[i].y_m - result.true_path[i - 1].y_m);
  }
  result.route = recorder.takeRoute();
  if (result.route.vectorCount() == 0) {
    *error = "teach: the route is too short for a single change vector (fewer than w frames)";
    return std::nullopt;
  }
  return result;
}

}  // namespace

std::optional<World> ClosedLoop::makeWorld(const Scenario& scenario, std::string* error) {
  WorldConfig config = scenario.world;
  if (config.route.size() < 2) {
    config.route = routePolyline(scenario.route);
  }
  return World::generate(config, error);
}

std::optional<TeachResult> ClosedLoop::teach(const Scenario& scenario, const World& world,
                                             const TraversalOptions& options, std::string* error) {
  return driveTeach(
      scenario, world, options, [](const nav::FrameInput&) {}, error);
}

std::optional<std::vector<EstimateRow>> ClosedLoop::compare(const Scenario& other,
                                                            const World& world,
                                                            const TeachResult& reference,
                                                            const TraversalOptions& options,
                                                            std::string* error) {
  std::vector<EstimateRow> rows;
  core::DriftEstimator estimator;
  if (auto e = estimator.configure(other.divs, other.camera.width, other.camera.height)) {
    *error = *e;
    return std::nullopt;
  }
  estimator.restart();
  core::FrameSelector selector(other.divs.selection_distance_m);
  bool have_origin = false;
  msg::Odometry origin;
  const core::TeachRoute teach = reference.route.teachRoute();
  std::size_t selected = 0;
  auto observe = [&](const nav::FrameInput& frame) {
    const msg::Odometry& odo = frame.odometry;
    if (!have_origin) {
      origin = odo;
      have_origin = true;
    }
    const double distance = odo.distance_m - origin.distance_m;
    if (!selector.offer(distance)) {
      return;
    }
    core::StepPosition position;
    position.index = selected++;
    position.distance_m = distance;
    position.time_s = static_cast<double>(odo.timestamp_ns - origin.timestamp_ns) * 1e-9;
    const core::DriftResult r = estimator.step(frame.image, position, teach);
    if (!r.valid()) {
      return;
    }
    EstimateRow row;
    row.t_s = position.time_s;
    row.estimate.timestamp_ns = frame.meta.timestamp_ns;
    row.estimate.use = msg::FrameUse::kPushed;
    row.estimate.selection_index = position.index;
    row.estimate.distance_m = distance;
    row.estimate.pose = nav::relative(origin.pose, odo.pose);
    nav::fillEstimate(r, row.estimate);
    if (options.keep_shift_vectors) {
      row.shift_vector.assign(estimator.shiftVector().begin(), estimator.shiftVector().end());
    }
    rows.push_back(std::move(row));
  };
  if (!driveTeach(other, world, options, observe, error)) {
    return std::nullopt;
  }
  return rows;
}

std::optional<ReplayResult> ClosedLoop::replay(const Scenario& s, const World& world,
                                               const TeachResult& teach,
                                               const TraversalOptions& options,
                                               std::string* error) {
  ReplayResult result;
  Rig rig(s, replayRobot(s));
  const msg::Pose2 start = nav::compose(
      teach.start_pose,
      msg::Pose2{0.0, s.replay_lateral_offset_m, s.replay_heading_offset_deg * kRadPerDeg});
  if (!rig.setUp(s, world, s.replay_conditions, start, error)) {
    return std::nullopt;
  }
  nav::ReplayController controller;
  if (auto e = controller.configure(s.divs, s.nav, rig.camera.width(), rig.camera.height())) {
    *error = *e;
    return std::nullopt;
  }
  common::SequenceWriter writer;
  if (!options.save_frames_dir.empty() && !writer.open(options.save_frames_dir, error)) {
    return std::nullopt;
  }
  const PathProjector projector(teach.true_path, teach.true_arc_m);
  const SimCamera::Fault fault = s.replay_camera_fault == "frozen"  ? SimCamera::Fault::kFrozen
                                 : s.replay_camera_fault == "blank" ? SimCamera::Fault::kBlank
                                                                    : SimCamera::Fault::kNone;
  bool started = false;
  msg::Odometry origin;
  PathRow last;
  SimFlightLog flight(options);
  controller.sampleChangeImage(flight.changeImageStep());
  const double timeout_s = 2.0 + s.timeout_factor * std::max(teach.duration_s, 1.0);
  while (rig.timeS() < timeout_s) {
    rig.advance();
    if (!rig.odometryValid()) {
      rig.send({});
      continue;
    }
    const msg::Odometry odo = rig.odometry;
    if (!started) {
      const std::optional<double> start_heading = startCheckHeading_rad(
          s, world, teach.start_pose, rig.renderer, rig.robot.pose(), rig.timeS());
      if (!controller.start(&teach.route, odo, start_heading)) {
        *error = std::string("replay: the taught route cannot be replayed: ") +
                 controller.startRefusal();
        return std::nullopt;
      }
      origin = odo;
      started = true;
      flight.mode(rig.robot.timeNs(), msg::Mode::kIdle, msg::Mode::kReplaying, "replay start");
      flight.route(rig.robot.timeNs(), msg::RouteEvent::Kind::kReplayStarted, s.name, &teach.route);
    }
    if (fault != SimCamera::Fault::kNone && rig.camera.fault() == SimCamera::Fault::kNone &&
        odo.distance_m - origin.distance_m >= s.replay_camera_fault_after_m) {
      rig.camera.setFault(fault);
    }
    hw::CameraFrame frame{};
    if (rig.camera.read(frame, 0) == hw::Status::kOk) {
      ++result.frames;
      const std::optional<nav::FrameInput> input = rig.frameInput(frame);
      const nav::ReplayFrameInfo info = input ? controller.onFrame(*input) : nav::ReplayFrameInfo{};
      const msg::DriftEstimate& estimate = controller.lastEstimate();
      if (input) {
        flight.queue().pushReplayFrame(estimate, input->meta.sequence, input->image,
                                       controller.estimator().stream().changeVector(),
                                       controller.shiftVector(), controller.ground().vector(),
                                       log::changeImageOf(controller.estimator().stream()));
      }
      if (info.low_confidence && result.low_confidence_at_m < 0.0) {
        result.low_confidence_at_m = estimate.distance_m;
      }
      if (info.selected) {
        const double t =
            static_cast<double>(input->odometry.timestamp_ns - origin.timestamp_ns) * 1e-9;
        if (writer.isOpen() && !writer.write(frame.image,
                                             {"", t, estimate.distance_m, estimate.pose.x_m,
                                              estimate.pose.y_m, estimate.pose.theta_rad},
                                             error)) {
          return std::nullopt;
        }
      }
      if (info.estimate) {
        EstimateRow row;
        row.t_s = rig.timeS();
        row.estimate = estimate;
        row.maneuver = info.maneuver_started;
        row.heading_target_deg = controller.headingOffsetTarget_rad() * kDegPerRad;
        row.filter = controller.driving().feedback().filter;
        const PathProjector::Projection now = projector.project(rig.robot.pose());
        row.true_lateral_m = now.lateral_m;
        row.true_heading_deg =
            nav::wrapAngle(rig.robot.pose().theta_rad - now.on_path.theta_rad) * kDegPerRad;
        if (options.keep_shift_vectors) {
          row.shift_vector.assign(controller.shiftVector().begin(), controller.shiftVector().end());
        }
        result.estimates.push_back(std::move(row));
        last.shift_columns = info.shift_columns;
        last.delta_theta_deg = info.delta_theta_deg;
        last.delta_y_m = info.delta_y_m;
        last.confidence = info.confidence;
      }
    }
    const msg::Twist command = controller.command(odo);
    rig.send(command);

    PathRow row = last;
    row.t_s = rig.timeS();
    row.truth = rig.robot.pose();
    row.odometry = nav::compose(teach.start_pose, nav::relative(origin.pose, odo.pose));
    row.distance_m = odo.distance_m - origin.distance_m;
    row.command = command;
    row.state = controller.state();
    const PathProjector::Projection p = projector.project(row.truth);
    row.teach = p.on_path;
    row.lateral_error_m = p.lateral_m;
    row.heading_error_deg = nav::wrapAngle(row.truth.theta_rad - p.on_path.theta_rad) * kDegPerRad;
    result.rows.push_back(row);
    msg::GroundTruth truth;
    truth.timestamp_ns = rig.robot.timeNs();
    truth.pose = row.truth;
    truth.taught_pose = row.teach;
    truth.lateral_error_m = row.lateral_error_m;
    truth.heading_error_deg = row.heading_error_deg;
    truth.replay = true;
    flight.period(rig, {rig.robot.timeNs(), command, msg::CommandSource::kReplay}, truth);
    if (!flight.flush(error)) {
      return std::nullopt;
    }
    if (controller.finished() && stopped(rig.robot)) {
      result.completed = true;
      break;
    }
  }
  flight.mode(rig.robot.timeNs(), msg::Mode::kReplaying, msg::Mode::kIdle,
              result.completed ? "the route's end was reached" : "timeout");
  if (!flight.flush(error)) {
    return std::nullopt;
  }
  result.duration_s = rig.timeS();
  result.maneuvers = controller.maneuverCount();
  return result;
}

RunMetrics ClosedLoop::metrics(const TeachResult& teach, const ReplayResult& replay) {
  RunMetrics m;
  m.completed = replay.completed;
  m.route_length_m = teach.true_arc_m.empty() ? 0.0 : teach.true_arc_m.back();
  m.maneuvers = replay.maneuvers;
  m.estimates = static_cast<int>(replay.estimates.size());
  if (replay.rows.empty() || teach.true_path.size() < 2) {
    return m;
  }
  const PathProjector projector(teach.true_path, teach.true_arc_m);
  double sum = 0.0;
  for (const PathRow& row : replay.rows) {
    m.max_lateral_error_m = std::max(m.max_lateral_error_m, std::abs(row.lateral_error_m));
    sum += std::abs(row.lateral_error_m);
  }
  m.mean_abs_lateral_error_m = sum / static_cast<double>(replay.rows.size());
  m.initial_lateral_error_m = replay.rows.front().lateral_error_m;
  const PathRow& end = replay.rows.back();
  const PathProjector::Projection p = projector.project(end.truth);
  m.final_lateral_error_m = p.lateral_m;
  m.final_heading_error_deg =
      nav::wrapAngle(end.truth.theta_rad - p.on_path.theta_rad) * kDegPerRad;
  m.final_along_track_error_m = p.along_m - m.route_length_m;
  const msg::Pose2& teach_end = teach.true_path.back();
  m.final_position_error_m =
      std::hypot(end.truth.x_m - teach_end.x_m, end.truth.y_m - teach_end.y_m);
  return m;
}

}  // namespace divsnav::sim
