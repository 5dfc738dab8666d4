#include "synthetic_flight_log.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <span>
#include <system_error>
#include <vector>

#include "divsnav/core/image_view.h"
#include "divsnav/log/flight_log.h"
#include "divsnav/log/flight_record.h"
#include "divsnav/log/mcap_reader.h"

namespace divsnav::bench {
namespace {

constexpr std::int64_t kMsNs = 1'000'000;
constexpr int kStepMs = 1000 / kOdometryHz;  // one odometry sample per step
constexpr int kBins = 50;                    // d
constexpr int kShiftHalf = 25;               // m: S(−m) … S(m)
constexpr int kFrameWidth = 640;
constexpr int kFrameHeight = 480;
constexpr int kThumbnailStep = 4;  // 160 × 120
constexpr int kChangeWidth = 80;
constexpr int kChangeHeight = 60;

/// A change image's counts Σ B over w = 8 binary images (levels k/8), 80 × 60, moving blobs.
void changeImageCounts(std::uint64_t frame, std::vector<std::uint8_t>& counts) {
  counts.resize(static_cast<std::size_t>(kChangeWidth) * kChangeHeight);
  for (int y = 0; y < kChangeHeight; ++y) {
    for (int x = 0; x < kChangeWidth; ++x) {
      const double v = std::sin(0.31 * x + 0.05 * static_cast<double>(frame)) *
                       std::cos(0.23 * y - 0.03 * static_cast<double>(frame));
      counts[static_cast<std::size_t>(y * kChangeWidth + x)] = static_cast<std::uint8_t>(
          std::clamp(static_cast<int>(std::lround(8.0 * (v - 0.2))), 0, 8));
    }
  }
}

class Generator {
 public:
  Generator() : queue_(std::size_t{16} << 20), rng_(7) {
    queue_.setFrameLogging({kThumbnailStep, kChangeImageEvery});
    // A textured world strip; each frame is a 640 × 480 view into it at its own column.
    texture_.resize(static_cast<std::size_t>(kTextureWidth) * kFrameHeight);
    std::normal_distribution<double> noise(0.0, 6.0);
    for (int y = 0; y < kFrameHeight; ++y) {
      for (int x = 0; x < kTextureWidth; ++x) {
        const double v = 128.0 + 60.0 * std::sin(0.045 * x) * std::cos(0.03 * y) +
                         30.0 * std::sin(0.011 * x + 0.02 * y) + noise(rng_);
        texture_[static_cast<std::size_t>(y) * kTextureWidth + static_cast<std::size_t>(x)] =
            static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
      }
    }
  }

  std::optional<std::string> run(const std::filesystem::path& path, double teach_s, double replay_s,
                                 SyntheticFlightLog& written) {
    const std::filesystem::path partial = path.string() + ".partial";
    const log::FlightLogMetadata metadata = {
        {"divsd", {{"program", "divsd"}, {"format", "divsnav flight log 1"}}},
        {"config",
         {{"divsd.toml",
           "# synthetic\n[camera]\nwidth = 640\nheight = 480\n[divs]\nbins = 50\n"
           "window = 8\n[flight_log]\nthumbnail_step = 4\n"}}}};
    if (auto e = file_.open(partial, metadata)) {
      return e;
    }
    std::int64_t t_ns = 1'000'000'000;
    if (auto e = phase(false, teach_s, t_ns, written)) {
      return e;
    }
    t_ns += 2'000'000'000;  // idle between the teach and the replay
    if (auto e = phase(true, replay_s, t_ns, written)) {
      return e;
    }
    if (auto e = file_.close()) {
      return e;
    }
    std::error_code ec;
    std::filesystem::rename(partial, path, ec);
    if (ec) {
      return "cannot rename " + partial.string() + ": " + ec.message();
    }
    log::McapReader reader;
    if (auto e = reader.open(path)) {
      return e;
    }
    written.messages = reader.statistics() ? reader.statistics()->message_count : 0;
    written.bytes = std::filesystem::file_size(path, ec);
    return std::nullopt;
  }

 private:
  static constexpr int kTextureWidth = kFrameWidth + 512;

  std::optional<std::string> drain() {
    std::span<const std::byte> record;
    while (queue_.peek(record)) {
      if (auto e = file_.write(record)) {
        return e;
      }
      queue_.pop();
    }
    return std::nullopt;
  }

  template <typename T>
  void push(const T& message) {
    (void)queue_.push(message);
  }

  /// A route event, and its metadata record (as divsd's recorder writes both).
  std::optional<std::string> route(std::int64_t t_ns, msg::RouteEvent::Kind kind,
                                   std::int64_t frames, double length_m) {
    msg::RouteEvent r;
    r.timestamp_ns = t_ns;
    r.kind = kind;
    r.complete = kind != msg::RouteEvent::Kind::kTeachFailed;
    std::strncpy(r.route, "corridor", sizeof r.route - 1);
    r.frames = static_cast<std::uint64_t>(frames);
    r.length_m = length_m;
    push(r);
    if (auto e = drain()) {
      return e;
    }
    return file_.addMetadata("route", {{"timestamp_ns", std::to_string(t_ns)},
                                       {"event", std::string(msg::toString(kind))},
                                       {"route", "corridor"},
                                       {"frames", std::to_string(frames)},
                                       {"length_m", std::to_string(length_m)},
                                       {"complete", r.complete ? "true" : "false"}});
  }

  std::optional<std::string> mode(std::int64_t t_ns, msg::Mode from, msg::Mode to,
                                  const char* reason) {
    msg::ModeChange m;
    m.timestamp_ns = t_ns;
    m.from = from;
    m.to = to;
    std::strncpy(m.reason, reason, sizeof m.reason - 1);
    push(m);
    return drain();
  }

  core::ImageView frame(std::uint64_t index) const {
    core::ImageView view;
    view.data = texture_.data() + (index * 3) % (kTextureWidth - kFrameWidth);
    view.width = kFrameWidth;
    view.height = kFrameHeight;
    view.stride_bytes = kTextureWidth;
    return view;
  }

  /// One teach (\a replay false) or replay of \a duration_s from \a t_ns (advanced to its end).
  std::optional<std::string> phase(bool replay, double duration_s, std::int64_t& t_ns,
                                   SyntheticFlightLog& written) {
    const msg::Mode active = replay ? msg::Mode::kReplaying : msg::Mode::kTeaching;
    if (replay) {
      if (auto e =
              route(t_ns, msg::RouteEvent::Kind::kReplayStarted, teach_frames_, teach_length_m_)) {
        return e;
      }
    } else if (auto e = route(t_ns, msg::RouteEvent::Kind::kTeachStarted, 0, 0.0)) {
      return e;
    }
    if (auto e = mode(t_ns, msg::Mode::kIdle, active, replay ? "replay start" : "teach start")) {
      return e;
    }
    const auto steps = static_cast<std::int64_t>(duration_s * 1000.0 / kStepMs);
    std::uniform_real_distribution<double> jitter(-1.0, 1.0);
    std::uint64_t frames = 0;
    double distance_m = 0.0;
    std::vector<float> change(kBins), floor(kBins);
    std::vector<double> shift(2 * kShiftHalf + 1);
    std::vector<std::uint8_t> counts;
    for (std::int64_t step = 0; step < steps; ++step) {
      const std::int64_t t = t_ns + step * kStepMs * kMsNs;
      const double time_s = static_cast<double>(step * kStepMs) * 1e-3;
      distance_m = kSpeedMps * time_s;
      const double lateral = replay ? 0.05 * std::sin(time_s / 40.0) : 0.0;
      msg::Odometry odometry;
      odometry.timestamp_ns = t;
      odometry.distance_m = distance_m;
      odometry.pose = {distance_m, lateral, 0.01 * std::sin(time_s / 20.0)};
      push(odometry);
      for (int c = 0; c < kCanFramesPerS / kOdometryHz; ++c) {
        msg::CanFrameRecord can;
        can.timestamp_ns = t + (c + 1) * 100'000;
        can.id = 0x181U + static_cast<std::uint32_t>(c);
        can.dlc = 8;
        can.transmitted = c == 0;
        for (std::uint8_t b = 0; b < 8; ++b) {
          can.data[b] = static_cast<std::uint8_t>(step + b);
        }
        push(can);
        ++written.can_frames;
      }
      if (step % (kOdometryHz / kLoopHz) == 0) {
        msg::VelocityCommand command;
        command.timestamp_ns = t + 500'000;
        command.twist = {kSpeedMps, replay ? -0.2 * lateral : 0.0};
        command.source = replay ? msg::CommandSource::kReplay : msg::CommandSource::kOperator;
        push(command);
        msg::WheelSetpoint setpoint;
        setpoint.timestamp_ns = t + 600'000;
        setpoint.wheel_speed_radps = {3.0 - command.twist.angular_radps,
                                      3.0 + command.twist.angular_radps};
        push(setpoint);
        msg::LoopTiming timing;
        timing.timestamp_ns = t + 400'000;
        timing.wake_late_ns = static_cast<std::int64_t>(40'000 + 20'000 * jitter(rng_));
        const bool new_estimate = replay && step % (kOdometryHz / kSelectedFramesPerS) == 0;
        timing.capture_to_command_ns =
            new_estimate ? static_cast<std::int64_t>(9'000'000 + 2'000'000 * jitter(rng_)) : 0;
        timing.estimation_ns = new_estimate ? 6'000'000 : 0;
        push(timing);
      }
      if (step % (kOdometryHz / kSelectedFramesPerS) == 0) {
        const std::int64_t capture = t + 200'000;
        for (int i = 0; i < kBins; ++i) {
          change[static_cast<std::size_t>(i)] = static_cast<float>(
              0.5 + 0.4 * std::sin(0.3 * i + 0.01 * static_cast<double>(frames)));
          floor[static_cast<std::size_t>(i)] = static_cast<float>(0.2 + 0.01 * i);
        }
        changeImageCounts(frames, counts);
        const log::ChangeImageView change_image{counts, kChangeWidth, kChangeHeight, 8};
        const auto teach_index =
            replay ? static_cast<std::int64_t>(frames % std::max<std::uint64_t>(teach_frames_, 1))
                   : static_cast<std::int64_t>(frames);
        if (replay) {
          const int selected = static_cast<int>(std::lround(6.0 * std::sin(time_s / 30.0)));
          for (int s = -kShiftHalf; s <= kShiftHalf; ++s) {
            const double gap = s - selected;
            shift[static_cast<std::size_t>(s + kShiftHalf)] =
                10.0 * std::exp(-gap * gap / 18.0) + 1.0 + 0.3 * jitter(rng_);
          }
          msg::DriftEstimate estimate;
          estimate.timestamp_ns = capture;
          estimate.selection_index = frames;
          estimate.use = msg::FrameUse::kPushed;
          estimate.status =
              frames < 8 ? msg::EstimateStatus::kFilling : msg::EstimateStatus::kEstimate;
          estimate.teach_index = static_cast<std::uint64_t>(teach_index);
          estimate.shift_columns = selected;
          estimate.confidence = 0.6 + 0.3 * jitter(rng_);
          estimate.delta_theta_deg = 0.8 * selected;
          estimate.delta_y_m = lateral;
          estimate.distance_m = distance_m;
          estimate.pose = odometry.pose;
          estimate.ground_valid = true;
          estimate.ground_lateral_m = lateral;
          estimate.ground_confidence = 0.5;
          queue_.pushReplayFrame(estimate, 1000 + frames, frame(frames), change, shift, floor,
                                 change_image);
          ++written.replay_frames;
          if (estimate.status == msg::EstimateStatus::kEstimate) {
            ++written.replay_estimates;
          }
        } else {
          queue_.pushTeachFrame(capture, 1000 + frames, frames, teach_index, distance_m,
                                frame(frames), change, change_image);
        }
        // Every kChangeImageEvery-th selected frame comes with a change image (replay: once
        // it estimates, as divsd's stage logs them).
        if (frames % kChangeImageEvery == 0 && (!replay || frames >= 8)) {
          ++(replay ? written.replay_change_images : written.teach_change_images);
        }
        ++frames;
      }
      if (auto e = drain()) {
        return e;
      }
    }
    t_ns += steps * kStepMs * kMsNs;
    if (auto e = mode(t_ns, active, msg::Mode::kIdle,
                      replay ? "the route's end was reached" : "teach stop")) {
      return e;
    }
    if (replay) {
      written.replay_distance_m = distance_m;
    } else {
      teach_frames_ = static_cast<std::int64_t>(frames);
      teach_length_m_ = distance_m;
      if (auto e =
              route(t_ns + 1, msg::RouteEvent::Kind::kTeachSaved, teach_frames_, teach_length_m_)) {
        return e;
      }
    }
    if (queue_.dropped() != 0) {
      return "the record queue dropped records";
    }
    return std::nullopt;
  }

  log::FlightLogFile file_;
  log::FlightRecordQueue queue_;
  std::mt19937 rng_;
  std::vector<std::uint8_t> texture_;
  std::int64_t teach_frames_ = 0;
  double teach_length_m_ = 0.0;
};

}  // namespace

std::optional<std::string> writeSyntheticFlightLog(const std::filesystem::path& path,
                                                   double teach_s, double replay_s,
                                                   SyntheticFlightLog& written) {
  written = SyntheticFlightLog{};
  Generator generator;
  return generator.run(path, teach_s, replay_s, written);
}

}  // namespace divsnav::bench
