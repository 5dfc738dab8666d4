#include "estimation_worker.h"

#include "divsnav/common/clock.h"
#include "divsnav/nav/frame_input.h"

namespace divsnav::daemon {

namespace {
constexpr std::size_t kOdometryHistorySamples = 256;  // 2.5 s of 100 Hz encoder samples
constexpr std::int64_t kIdleWait_ns = 50'000'000;
}  // namespace

EstimationWorker::EstimationWorker(Channels& channels, hw::Clock& clock, FramePool& pool,
                                   const std::array<const nav::Route*, 2>& routes, TeachSink& sink)
    : channels_(channels), clock_(clock), pool_(pool), routes_(routes), sink_(sink) {}

std::optional<std::string> EstimationWorker::configure(const core::DivsParams& divs,
                                                       const nav::NavParams& nav,
                                                       std::size_t max_frames,
                                                       std::int64_t odometry_max_hold_ns) {
  if (auto e = recorder_.configure(divs, nav, pool_.width, pool_.height, max_frames)) {
    return "teach recorder: " + *e;
  }
  if (auto e = estimation_.configure(divs, nav, pool_.width, pool_.height)) {
    return "estimation stage: " + *e;
  }
  if (auto e = history_.configure(kOdometryHistorySamples, odometry_max_hold_ns)) {
    return "odometry history: " + *e;
  }
  return std::nullopt;
}

void EstimationWorker::setFlightLog(log::FlightRecordQueue* queue, int change_image_step) {
  log_ = queue;
  const int step = queue != nullptr ? change_image_step : 0;
  recorder_.sampleChangeImage(step);
  estimation_.sampleChangeImage(step);
}

void EstimationWorker::handle(const EstimationCommand& c, std::int64_t now_ns) {
  using Kind = EstimationCommand::Kind;
  switch (c.kind) {
    case Kind::kStartTeach:
      recorder_.start(c.origin);
      teaching_ = true;
      want_start_view_ = start_view_hfov_deg_ > 0.0;
      sink_.begin(c.name, now_ns);
      return;
    case Kind::kStopTeach:
      if (teaching_) {
        teaching_ = false;
        sink_.end(c.complete, now_ns);
      }
      return;
    case Kind::kStartReplay: {
      EstimationOutput out;
      if (c.route_slot >= 0 && c.route_slot < 2 && routes_[c.route_slot] != nullptr &&
          estimation_.start(routes_[c.route_slot], c.origin)) {
        replaying_ = true;
        feedback_version_ = 0;
        out.kind = EstimationOutput::Kind::kReplayStarted;
        out.ground_steers = estimation_.groundSteers();
      } else {
        out.kind = EstimationOutput::Kind::kReplayRefused;
        out.reason = estimation_.startRefusal() != nullptr ? estimation_.startRefusal()
                                                           : "the route cannot be replayed";
      }
      (void)channels_.estimates.tryPush(out);
      channels_.command_bell.ring();
      return;
    }
    case Kind::kStopReplay:
      estimation_.stop();
      replaying_ = false;
      return;
  }
}

void EstimationWorker::process(const PooledFrame& frame, std::int64_t now_ns) {
  core::ImageView view;
  view.data = pool_.pixels[frame.slot].data();
  view.width = pool_.width;
  view.height = pool_.height;
  view.stride_bytes = pool_.width;
  // Start views: the teach's first frame (where the route starts), and while idle the newest
  // frame (what `replay start` compares with it). Not while replaying: no cost on its path.
  if (start_view_hfov_deg_ > 0.0 && (want_start_view_ || (!teaching_ && !replaying_)) &&
      nav::makeStartView(view, start_view_hfov_deg_, frame.received_ns, view_)) {
    if (want_start_view_) {
      want_start_view_ = false;
      sink_.startView(view_);
    } else {
      (void)channels_.current_view.write(view_);
    }
  }
  const nav::OdometryLookup lookup = history_.at(frame.timestamp_ns);
  if (!lookup.valid()) {
    ++frames_without_odometry_;
    return;
  }
  const nav::FrameInput input =
      nav::makeFrameInput(view, frame.timestamp_ns, lookup.odometry, frame.sequence);
  if (teaching_) {
    const nav::TeachFrameResult r = recorder_.step(input, now_ns);
    if (r == nav::TeachFrameResult::kProfile || r == nav::TeachFrameResult::kVector) {
      sink_.frame(recorder_.route(), recorder_.route().profileSize() - 1);
      logTeachFrame(input, r);
    }
    return;
  }
  if (replaying_) {
    EstimationOutput out;
    out.kind = EstimationOutput::Kind::kEstimate;
    const std::int64_t started_wall_ns = common::monotonicNowNs();
    out.estimate = estimation_.step(input, now_ns);
    out.estimation_wall_ns = common::monotonicNowNs() - started_wall_ns;
    out.received_wall_ns = frame.received_wall_ns;
    if (channels_.estimates.tryPush(out)) {
      channels_.command_bell.ring();
    }
    logEstimate(input, out.estimate);  // after the command loop has it: off the latency
  }
}

void EstimationWorker::logTeachFrame(const nav::FrameInput& input, nav::TeachFrameResult result) {
  if (log_ == nullptr) {
    return;
  }
  const nav::Route& route = recorder_.route();
  const std::size_t index = route.profileSize() - 1;
  const bool vector = result == nav::TeachFrameResult::kVector;
  log_->pushTeachFrame(input.meta.timestamp_ns, input.meta.sequence, index,
                       vector ? static_cast<std::int64_t>(route.vectorCount()) - 1 : -1,
                       route.profileDistance_m()[index], input.image,
                       vector ? recorder_.stream().changeVector() : std::span<const float>{},
                       log::changeImageOf(recorder_.stream()));
}

void EstimationWorker::logEstimate(const nav::FrameInput& input,
                                   const msg::DriftEstimate& estimate) {
  if (log_ == nullptr) {
    return;
  }
  const core::DivsStream& stream = estimation_.estimator().stream();
  log_->pushReplayFrame(estimate, input.meta.sequence, input.image, stream.changeVector(),
                        estimation_.shiftVector(), estimation_.ground().vector(),
                        log::changeImageOf(stream));
}

void EstimationWorker::run() {
  while (!channels_.stop.load(std::memory_order_acquire)) {
    channels_.heartbeats.estimation.fetch_add(1, std::memory_order_relaxed);
    const std::uint32_t seen = channels_.estimation_bell.seen();
    const std::int64_t now_ns = clock_.nowNs();
    EstimationCommand command;
    while (channels_.estimation_commands.tryPop(command)) {
      handle(command, now_ns);
    }
    msg::Odometry odometry;
    while (channels_.odometry.tryPop(odometry)) {
      (void)history_.push(odometry);
    }
    msg::VelocityCommand operator_command;
    const std::uint64_t ov = channels_.operator_command.read(operator_command);
    if (ov != operator_version_) {
      operator_version_ = ov;
      recorder_.step(operator_command);
    }
    if (replaying_) {
      msg::DrivingFeedback feedback;
      const std::uint64_t fv = channels_.feedback.read(feedback);
      if (fv != feedback_version_ && fv != 0) {
        feedback_version_ = fv;
        estimation_.step(feedback);
      }
    }
    PooledFrame frame;
    if (channels_.frames.tryPop(frame)) {
      process(frame, now_ns);
      (void)channels_.free_frames.tryPush(frame.slot);
      continue;  // more may be queued
    }
    (void)channels_.estimation_bell.waitFor(seen, kIdleWait_ns);
  }
}

}  // namespace divsnav::daemon
