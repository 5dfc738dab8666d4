#include "command_loop.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <thread>

#include "divsnav/common/clock.h"
#include "divsnav/core/units.h"

namespace divsnav::daemon {

using msg::FaultKind;
using msg::Mode;

namespace {

constexpr std::array<FaultKind, 5> kAllFaults = {FaultKind::kCameraStale, FaultKind::kOdometryStale,
                                                 FaultKind::kHeartbeatLost, FaultKind::kBusOff,
                                                 FaultKind::kLowConfidence};

bool usable(const msg::DriftEstimate& e) {
  return e.use == msg::FrameUse::kPushed && e.status == msg::EstimateStatus::kEstimate &&
         !e.low_confidence;
}

}  // namespace

CommandLoop::CommandLoop(Channels& channels, hw::Clock& clock, hw::WheelCommandSender& sender,
                         const std::array<const nav::Route*, 2>& routes)
    : channels_(channels), clock_(clock), sender_(sender), routes_(routes) {}

void CommandLoop::setFlightLog(log::FlightRecordQueue* queue) {
  log_ = queue;
  if (queue == nullptr) {
    sender_.transmitter().observeFrames(nullptr, nullptr);
    return;
  }
  sender_.transmitter().observeFrames(
      [](void* context, const hw::CanFrame& frame) {
        auto* loop = static_cast<CommandLoop*>(context);
        msg::CanFrameRecord r;
        r.timestamp_ns = loop->clock_.nowNs();
        r.id = frame.id;
        r.dlc = frame.dlc;
        r.extended = frame.extended;
        r.error = frame.error;
        r.transmitted = true;
        std::memcpy(r.data, frame.data.data(), sizeof r.data);
        (void)loop->log_->push(r);
      },
      this);
}

std::optional<std::string> CommandLoop::configure(const CommandLoopConfig& config) {
  if (config.period_ns <= 0) {
    return "command loop: the period must be positive";
  }
  config_ = config;
  faults_ = FaultMonitor(config.limits);
  if (auto e = driving_.configure(config.divs, config.nav)) {
    return "driving stage: " + *e;
  }
  return std::nullopt;
}

void CommandLoop::postEvent(const DaemonEvent& event) {
  (void)channels_.events.tryPush(event);  // full: the control thread is behind; status still shows
}

void CommandLoop::setMode(Mode mode, std::int64_t now_ns, const char* reason) {
  if (mode == mode_) {
    return;
  }
  DaemonEvent e;
  e.kind = DaemonEvent::Kind::kModeChange;
  e.timestamp_ns = now_ns;
  e.from = mode_;
  e.to = mode;
  e.reason = reason;
  mode_ = mode;
  channels_.mode.store(mode, std::memory_order_release);
  postEvent(e);
}

void CommandLoop::reply(const ModeRequest& request, bool ok, const char* reason) {
  (void)channels_.replies.tryPush(ModeReply{request.id, ok, mode_, reason});
}

void CommandLoop::stopTeach(bool complete) {
  EstimationCommand c;
  c.kind = EstimationCommand::Kind::kStopTeach;
  c.complete = complete;
  (void)channels_.estimation_commands.tryPush(c);
  channels_.estimation_bell.ring();
}

void CommandLoop::stopReplay() {
  driving_.stop();
  replay_started_ = false;
  EstimationCommand c;
  c.kind = EstimationCommand::Kind::kStopReplay;
  (void)channels_.estimation_commands.tryPush(c);
  channels_.estimation_bell.ring();
}

void CommandLoop::handleRequest(const ModeRequest& r, std::int64_t now_ns) {
  using Kind = ModeRequest::Kind;
  switch (r.kind) {
    case Kind::kStartTeach:
    case Kind::kStartReplay: {
      if (mode_ != Mode::kIdle || pending_start_) {
        reply(r, false, "busy: stop the current teach or replay first");
        return;
      }
      if (faults_.any()) {
        reply(r, false, "a fault is active");
        return;
      }
      if (!odometryValid()) {
        reply(r, false, "no odometry from the motor controller yet");
        return;
      }
      EstimationCommand c;
      c.origin = link_.odometry;
      if (r.kind == Kind::kStartTeach) {
        c.kind = EstimationCommand::Kind::kStartTeach;
        c.name = r.name;
        (void)channels_.estimation_commands.tryPush(c);
        channels_.estimation_bell.ring();
        origin_ = link_.odometry;
        progress_m_ = 0.0;
        route_length_m_ = 0.0;
        have_estimate_ = false;
        setMode(Mode::kTeaching, now_ns, "teach started");
        reply(r, true, nullptr);
        return;
      }
      if (r.route_slot < 0 || r.route_slot > 1 || routes_[r.route_slot] == nullptr ||
          routes_[r.route_slot]->empty()) {
        reply(r, false, "the route is empty");
        return;
      }
      c.kind = EstimationCommand::Kind::kStartReplay;
      c.route_slot = r.route_slot;
      (void)channels_.estimation_commands.tryPush(c);
      channels_.estimation_bell.ring();
      pending_start_ = true;
      pending_request_ = r;
      origin_ = link_.odometry;
      return;  // answered when the estimation stage has taken the route
    }
    case Kind::kStopTeach:
      if (mode_ != Mode::kTeaching) {
        reply(r, false, "not teaching");
        return;
      }
      stopTeach(true);
      setMode(Mode::kIdle, now_ns, "teach stopped");
      reply(r, true, nullptr);
      return;
    case Kind::kStopReplay:
      if (!replay_started_) {
        reply(r, false, "no replay to stop");
        return;
      }
      stopReplay();
      if (mode_ != Mode::kFault) {
        setMode(Mode::kIdle, now_ns, "replay stopped");
      }
      reply(r, true, nullptr);
      return;
    case Kind::kPause:
      if (mode_ != Mode::kReplaying) {
        reply(r, false, "not replaying");
        return;
      }
      setMode(Mode::kPaused, now_ns, "paused");
      reply(r, true, nullptr);
      return;
    case Kind::kResume:
      if (mode_ == Mode::kFault) {
        reply(r, false, "a fault is active: recover first");
        return;
      }
      if (mode_ != Mode::kPaused) {
        reply(r, false, "not paused");
        return;
      }
      last_usable_estimate_ns_ = now_ns;  // the low-confidence time runs from here
      setMode(Mode::kReplaying, now_ns, "resumed");
      reply(r, true, nullptr);
      return;
    case Kind::kRecover: {
      if (mode_ != Mode::kFault) {
        reply(r, false, "no fault to recover from");
        return;
      }
      faults_.clearLatched();
      low_confidence_distance_ = false;
      if (faults_.any()) {
        reply(r, false, "the fault's cause is still there");
        return;
      }
      setMode(replay_started_ ? Mode::kPaused : Mode::kIdle, now_ns, "recovered on command");
      reply(r, true, nullptr);
      return;
    }
    case Kind::kShutdown:
      if (mode_ == Mode::kTeaching) {
        stopTeach(false);
      }
      if (replay_started_) {
        stopReplay();
      }
      setMode(Mode::kIdle, now_ns, "shutting down");
      reply(r, true, nullptr);
      return;
  }
}

void CommandLoop::handleEstimation(const EstimationOutput& out, std::int64_t now_ns) {
  using Kind = EstimationOutput::Kind;
  switch (out.kind) {
    case Kind::kReplayStarted:
      if (!pending_start_) {
        return;
      }
      pending_start_ = false;
      if (mode_ != Mode::kIdle || faults_.any()) {
        // Something happened meanwhile (a fault): do not start driving.
        stopReplay();
        reply(pending_request_, false, "a fault became active while the replay started");
        return;
      }
      route_slot_ = pending_request_.route_slot;
      driving_.start(routes_[route_slot_], origin_, out.ground_steers,
                     pending_request_.has_start_heading
                         ? std::optional<double>(pending_request_.start_heading_rad)
                         : std::nullopt);
      channels_.feedback.write(driving_.feedback());
      replay_started_ = true;
      progress_m_ = 0.0;
      route_length_m_ = routes_[route_slot_]->length_m();
      have_estimate_ = false;
      low_confidence_distance_ = false;
      last_usable_estimate_ns_ = now_ns;
      setMode(Mode::kReplaying, now_ns, "replay started");
      reply(pending_request_, true, nullptr);
      return;
    case Kind::kReplayRefused:
      if (pending_start_) {
        pending_start_ = false;
        reply(pending_request_, false, out.reason);
      }
      return;
    case Kind::kEstimate:
      break;
  }
  if (mode_ != Mode::kReplaying) {
    return;  // paused or stopped: the robot stands, estimates change nothing
  }
  const msg::DriftEstimate& e = out.estimate;
  channels_.feedback.write(driving_.step(e, now_ns));
  if (e.low_confidence) {
    low_confidence_distance_ = true;
  }
  if (e.use == msg::FrameUse::kPushed) {
    if (latency_from_ns_ == 0 || out.received_wall_ns < latency_from_ns_) {
      latency_from_ns_ = out.received_wall_ns;
    }
    estimation_.add(out.estimation_wall_ns);
    last_estimation_ns_ = out.estimation_wall_ns;
    if (e.status == msg::EstimateStatus::kEstimate) {
      have_estimate_ = true;
      last_estimate_ = e;
    }
  }
  if (usable(e)) {
    last_usable_estimate_ns_ = now_ns;
  }
}

void CommandLoop::evaluateFaults(std::int64_t now_ns) {
  FaultInputs in;
  in.now_ns = now_ns;
  in.last_frame_ns = channels_.last_frame_ns.load(std::memory_order_acquire);
  in.last_odometry_ns = link_.last_encoder_ns;
  in.last_heartbeat_ns = link_.last_heartbeat_ns;
  in.bus_off_since_ns = link_.bus_off_since_ns;
  in.low_confidence_distance = mode_ == Mode::kReplaying && low_confidence_distance_;
  in.replay_driving = mode_ == Mode::kReplaying;
  in.last_usable_estimate_ns = last_usable_estimate_ns_;
  const std::uint32_t before = faults_.activeMask();
  const std::uint32_t raised = faults_.evaluate(in);
  const std::uint32_t cleared = before & ~faults_.activeMask();
  for (const FaultKind kind : kAllFaults) {
    const std::uint32_t bit = FaultMonitor::bit(kind);
    if ((raised & bit) != 0) {
      have_last_fault_ = true;
      last_fault_kind_ = kind;
      last_fault_reason_ = faults_.reason(kind);
      last_fault_onset_ns_ = faults_.onsetNs(kind);
      last_fault_zero_after_ms_ = -1.0;
      DaemonEvent e;
      e.kind = DaemonEvent::Kind::kFaultRaised;
      e.timestamp_ns = faults_.onsetNs(kind);
      e.fault = kind;
      e.reason = faults_.reason(kind);
      postEvent(e);
    }
    if ((cleared & bit) != 0) {
      DaemonEvent e;
      e.kind = DaemonEvent::Kind::kFaultCleared;
      e.timestamp_ns = now_ns;
      e.fault = kind;
      postEvent(e);
    }
  }
  if (raised != 0 && mode_ != Mode::kFault) {
    if (mode_ == Mode::kTeaching) {
      stopTeach(false);  // kept up to here, marked interrupted
    }
    // A replay start still pending is refused when the estimation stage answers (kReplayStarted
    // sees the fault).
    setMode(Mode::kFault, now_ns, last_fault_reason_);
  }
  if (mode_ == Mode::kFault && !faults_.any() && config_.auto_recover) {
    setMode(replay_started_ ? Mode::kPaused : Mode::kIdle, now_ns,
            "recovered: the devices are back");
  }
}

void CommandLoop::sendCommand(std::int64_t now_ns) {
  if (mode_ == Mode::kTeaching) {
    return;  // the operator's commander drives; the firmware's deadman guards it
  }
  if (mode_ == Mode::kReplaying) {
    command_ = driving_.step(link_.odometry, now_ns);
    channels_.feedback.write(driving_.feedback());
    progress_m_ = std::max(0.0, link_.odometry.distance_m - origin_.distance_m);
    if (driving_.state() == nav::DrivingState::kFinished) {
      stopReplay();
      progress_m_ = route_length_m_;
      DaemonEvent e;
      e.kind = DaemonEvent::Kind::kRouteEnd;
      e.timestamp_ns = now_ns;
      e.value = progress_m_;
      postEvent(e);
      setMode(Mode::kIdle, now_ns, "the route's end was reached");
      command_ = msg::VelocityCommand{now_ns, {}, msg::CommandSource::kSafety};
    }
  } else {
    command_ = msg::VelocityCommand{now_ns, {}, msg::CommandSource::kSafety};
  }
  const hw::Status s = sender_.send(command_, now_ns);
  const std::int64_t sent_ns = clock_.nowNs();
  if (s == hw::Status::kOk) {
    ++sent_;
  } else {
    ++write_failures_;
  }
  if (have_last_fault_ && last_fault_zero_after_ms_ < 0.0 && mode_ == Mode::kFault) {
    // The first zero set-point after the onset (sent, or attempted on a bus that is off).
    last_fault_zero_after_ms_ =
        static_cast<double>(sent_ns - last_fault_onset_ns_) / static_cast<double>(1'000'000);
    DaemonEvent e;
    e.kind = DaemonEvent::Kind::kZeroCommanded;
    e.timestamp_ns = sent_ns;
    e.fault = last_fault_kind_;
    e.value = last_fault_zero_after_ms_;
    postEvent(e);
  }
  msg::LoopTiming timing;
  timing.timestamp_ns = now_ns;
  timing.wake_late_ns = wake_late_ns_;
  if (latency_from_ns_ != 0) {
    timing.capture_to_command_ns = common::monotonicNowNs() - latency_from_ns_;
    timing.estimation_ns = last_estimation_ns_;
    capture_to_command_.add(timing.capture_to_command_ns);
    latency_from_ns_ = 0;
  }
  if (log_ != nullptr) {  // after the set-point went out: off the latency
    timing.overruns = static_cast<std::uint32_t>(overruns_);
    (void)log_->push(command_);
    (void)log_->push(sender_.lastSetpoint());
    (void)log_->push(timing);
  }
}

void CommandLoop::publishStatus(std::int64_t now_ns) {
  StatusSnapshot& s = status_;
  s.timestamp_ns = now_ns;
  s.ticks = ticks_;
  s.mode = mode_;
  s.route_slot = replay_started_ || mode_ == Mode::kIdle ? route_slot_ : -1;
  s.teaching = mode_ == Mode::kTeaching;
  s.replay_interrupted = replay_started_ && mode_ != Mode::kReplaying;
  if (mode_ == Mode::kTeaching) {
    progress_m_ = std::max(0.0, link_.odometry.distance_m - origin_.distance_m);
    route_length_m_ = progress_m_;
  }
  s.progress_m = progress_m_;
  s.route_length_m = route_length_m_;
  s.have_estimate = have_estimate_;
  s.estimate = last_estimate_;
  for (const FaultKind kind : kAllFaults) {
    FaultStatus& f = s.faults[static_cast<std::size_t>(kind)];
    f.active = faults_.active(kind);
    f.since_ns = f.active ? faults_.onsetNs(kind) : 0;
    f.reason = f.active ? faults_.reason(kind) : nullptr;
  }
  s.have_last_fault = have_last_fault_;
  s.last_fault_kind = last_fault_kind_;
  s.last_fault_reason = last_fault_reason_;
  s.last_fault_zero_after_ms = last_fault_zero_after_ms_;
  s.rate_hz = static_cast<double>(core::kNsPerS) / static_cast<double>(config_.period_ns);
  if (ticks_ % 25 == 0) {  // the percentiles scan the histograms: twice a second at 50 Hz
    s.period_jitter_p50_us = jitter_.percentile_us(50.0);
    s.period_jitter_p99_us = jitter_.percentile_us(99.0);
    s.period_jitter_max_us = jitter_.max_us();
    s.capture_to_command_p50_us = capture_to_command_.percentile_us(50.0);
    s.capture_to_command_p99_us = capture_to_command_.percentile_us(99.0);
    s.capture_to_command_max_us = capture_to_command_.max_us();
    s.capture_to_command_count = capture_to_command_.count();
    s.estimation_p50_us = estimation_.percentile_us(50.0);
    s.estimation_p99_us = estimation_.percentile_us(99.0);
    s.estimation_max_us = estimation_.max_us();
  }
  s.overruns = overruns_;
  s.setpoints_sent = sent_;
  s.setpoint_write_failures = write_failures_;
  s.last_command = command_.twist;
  channels_.status.write(s);
}

void CommandLoop::freezeForTest() const {
  // Stuck as a deadlocked step would be: no heartbeat, no set-point, no reply, until the stop.
  while (!channels_.stop.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

void CommandLoop::run() {
  std::int64_t deadline_ns = clock_.nowNs();
  faults_.start(deadline_ns);
  const std::int64_t freeze_at_ns = config_.test_freeze_after_ns > 0
                                        ? deadline_ns + config_.test_freeze_after_ns
                                        : std::numeric_limits<std::int64_t>::max();
  while (!channels_.stop.load(std::memory_order_acquire)) {
    channels_.heartbeats.command.fetch_add(1, std::memory_order_relaxed);
    const std::uint32_t seen = channels_.command_bell.seen();
    const std::int64_t now_ns = clock_.nowNs();
    if (now_ns >= freeze_at_ns) {
      freezeForTest();
      break;
    }
    (void)channels_.link.read(link_);
    ModeRequest request;
    while (channels_.requests.tryPop(request)) {
      handleRequest(request, now_ns);
    }
    EstimationOutput output;
    while (channels_.estimates.tryPop(output)) {
      handleEstimation(output, now_ns);
    }
    if (now_ns >= deadline_ns) {
      // A period: the fixed-rate tick. Its lateness on the wall clock (on a simulated clock the
      // deadline's wall time): what the scheduler adds.
      wake_late_ns_ = common::monotonicNowNs() - clock_.monotonicDeadlineNs(deadline_ns);
      jitter_.add(wake_late_ns_);
      deadline_ns += config_.period_ns;
      if (deadline_ns <= now_ns) {
        // Missed at least one whole period: count it, and keep the phase.
        const std::int64_t missed = (now_ns - deadline_ns) / config_.period_ns + 1;
        overruns_ += static_cast<std::uint64_t>(missed);
        deadline_ns += missed * config_.period_ns;
      }
      ++ticks_;
      evaluateFaults(now_ns);
      sendCommand(now_ns);
      publishStatus(now_ns);
    } else if (latency_from_ns_ != 0 && mode_ == Mode::kReplaying) {
      // An estimate changed the command: send it now, between periods.
      wake_late_ns_ = -1;
      sendCommand(now_ns);
    }
    (void)channels_.command_bell.waitUntil(seen, clock_.wakeDeadlineNs(deadline_ns));
  }
  // Leaving: the robot stops.
  command_ = msg::VelocityCommand{clock_.nowNs(), {}, msg::CommandSource::kSafety};
  (void)sender_.send(command_, command_.timestamp_ns);
  publishStatus(clock_.nowNs());
}

}  // namespace divsnav::daemon
