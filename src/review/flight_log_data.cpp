#include "divsnav/review/flight_log_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string_view>
#include <system_error>

#include "divsnav/log/mcap_reader.h"

namespace divsnav::review {
namespace {

constexpr std::array<std::string_view, 13> kFlightLogTopics{"/odometry",
                                                            "/divs/drift_estimate",
                                                            "/control/velocity_command",
                                                            "/control/wheel_setpoint",
                                                            "/daemon/mode",
                                                            "/daemon/fault",
                                                            "/daemon/loop_timing",
                                                            "/can/frames",
                                                            "/divs/change_vector",
                                                            "/divs/shift_vector",
                                                            "/divs/floor_vector",
                                                            "/camera/thumbnail",
                                                            "/sim/ground_truth"};

PlanarPose poseOf(const nlohmann::json& j) {
  PlanarPose p;
  if (j.is_object()) {
    p.x_m = j.value("x_m", 0.0);
    p.y_m = j.value("y_m", 0.0);
    p.theta_rad = j.value("theta_rad", 0.0);
  }
  return p;
}

/// The loader's state between messages.
class Loader {
 public:
  explicit Loader(FlightLogData& out) : out_(out) {}

  void message(std::string_view topic, std::int64_t log_ns, const nlohmann::json& j) {
    if (topic == "/daemon/mode") {
      mode(log_ns, j);
    } else if (topic == "/odometry") {
      odometry(j);
    } else if (topic == "/divs/drift_estimate") {
      estimate(log_ns, j);
    } else if (topic == "/divs/shift_vector") {
      shift(log_ns, j);
    } else if (topic == "/divs/change_vector") {
      changeVector(log_ns, j);
    } else if (topic == "/camera/thumbnail") {
      thumbnail(log_ns, j);
    } else if (topic == "/control/velocity_command") {
      command(j);
    } else if (topic == "/sim/ground_truth") {
      groundTruth(log_ns, j);
    } else if (topic == "/daemon/fault") {
      fault(log_ns, j);
    } else if (topic == "/daemon/loop_timing") {
      ++out_.loop_ticks;
      const double c = j.value("capture_to_command_us", 0.0);
      if (c > 0.0) {
        out_.capture_to_command_us.push_back(static_cast<float>(c));
      }
      out_.loop_overruns =
          std::max<std::uint64_t>(out_.loop_overruns, j.value("overruns", std::uint64_t{0}));
    }
    if (current_ >= 0) {
      auto& seg = out_.segments[static_cast<std::size_t>(current_)];
      seg.end_ns = std::max(seg.end_ns, log_ns);
    }
  }

  void finish() {
    if (!out_.modes.empty()) {
      out_.modes.back().end_ns = out_.end_ns;
    }
    for (FaultSpan& f : out_.faults) {
      if (!f.cleared) {
        f.end_ns = out_.end_ns;
      }
    }
    int last_teach = -1;
    for (std::size_t i = 0; i < out_.segments.size(); ++i) {
      Segment& seg = out_.segments[i];
      if (seg.kind == Segment::Kind::kTeach) {
        last_teach = static_cast<int>(i);
      } else {
        seg.teach_segment = last_teach;
      }
    }
  }

 private:
  Segment& open(Segment::Kind kind, std::int64_t log_ns, bool from_mode) {
    Segment seg;
    seg.kind = kind;
    seg.number =
        1 + static_cast<int>(std::count_if(out_.segments.begin(), out_.segments.end(),
                                           [kind](const Segment& s) { return s.kind == kind; }));
    seg.start_ns = log_ns;
    seg.end_ns = log_ns;
    seg.started_in_log = from_mode;
    out_.segments.push_back(std::move(seg));
    current_ = static_cast<int>(out_.segments.size()) - 1;
    origin_set_ = false;
    return out_.segments.back();
  }

  /// The segment a message of a known phase belongs to: the latest segment when it is of that
  /// kind (open or just closed: a frame recorded at the mode change), else a new one.
  Segment& segmentFor(Segment::Kind kind, std::int64_t log_ns) {
    if (!out_.segments.empty() && out_.segments.back().kind == kind) {
      Segment& seg = out_.segments.back();
      seg.end_ns = std::max(seg.end_ns, log_ns);
      return seg;
    }
    return open(kind, log_ns, false);
  }

  static Segment::Kind phaseOf(const nlohmann::json& j) {
    return j.value("phase", std::string()) == "teach" ? Segment::Kind::kTeach
                                                      : Segment::Kind::kReplay;
  }

  void mode(std::int64_t log_ns, const nlohmann::json& j) {
    const std::string from = j.value("from", std::string());
    const std::string to = j.value("to", std::string());
    const std::string reason = j.value("reason", std::string());
    if (!out_.modes.empty()) {
      out_.modes.back().end_ns = log_ns;
    } else if (!from.empty() && log_ns > out_.start_ns) {
      out_.modes.push_back(ModeSpan{out_.start_ns, log_ns, from, "(before the log)"});
    }
    out_.modes.push_back(ModeSpan{log_ns, log_ns, to, reason});
    const bool keep_open =
        current_ >= 0 &&
        (to == "paused" ||
         (from == "paused" &&
          ((to == "replaying" &&
            out_.segments[static_cast<std::size_t>(current_)].kind == Segment::Kind::kReplay) ||
           (to == "teaching" &&
            out_.segments[static_cast<std::size_t>(current_)].kind == Segment::Kind::kTeach))));
    if (keep_open) {
      return;
    }
    if (current_ >= 0) {
      Segment& seg = out_.segments[static_cast<std::size_t>(current_)];
      seg.end_ns = log_ns;
      seg.end_reason = to + (reason.empty() ? "" : ": " + reason);
      current_ = -1;
    }
    if (to == "teaching") {
      open(Segment::Kind::kTeach, log_ns, true);
    } else if (to == "replaying") {
      open(Segment::Kind::kReplay, log_ns, true);
    }
  }

  void odometry(const nlohmann::json& j) {
    if (current_ < 0) {
      return;
    }
    Segment& seg = out_.segments[static_cast<std::size_t>(current_)];
    const PlanarPose p = poseOf(j.value("pose", nlohmann::json()));
    const double d = j.value("distance_m", 0.0);
    if (!origin_set_) {
      origin_ = p;
      origin_distance_m_ = d;
      origin_set_ = true;
    }
    const double c = std::cos(origin_.theta_rad);
    const double s = std::sin(origin_.theta_rad);
    const double dx = p.x_m - origin_.x_m;
    const double dy = p.y_m - origin_.y_m;
    OdometrySample o;
    o.timestamp_ns = j.value("timestamp_ns", std::int64_t{0});
    o.distance_m = d - origin_distance_m_;
    o.pose = {c * dx + s * dy, -s * dx + c * dy,
              std::remainder(p.theta_rad - origin_.theta_rad, 2.0 * M_PI)};
    seg.odometry.push_back(o);
  }

  void estimate(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(Segment::Kind::kReplay, log_ns);
    EstimateSample e;
    e.timestamp_ns = j.value("timestamp_ns", std::int64_t{0});
    e.is_estimate = j.value("status", std::string()) == "estimate";
    e.use = j.value("use", std::string());
    e.shift_columns = j.value("shift_columns", 0);
    e.teach_index = j.value("teach_index", -1);
    e.confidence = j.value("confidence", 0.0);
    e.delta_theta_deg = j.value("delta_theta_deg", 0.0);
    e.delta_y_m = j.value("delta_y_m", 0.0);
    e.distance_m = j.value("distance_m", 0.0);
    seg.estimates.push_back(std::move(e));
  }

  void shift(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    ShiftSample s;
    s.timestamp_ns = j.value("timestamp_ns", std::int64_t{0});
    s.teach_index = j.value("teach_index", -1);
    s.first_index = j.value("first_index", 0);
    s.distance_m = j.value("distance_m", 0.0);
    if (const auto it = j.find("values"); it != j.end() && it->is_array()) {
      s.values.reserve(it->size());
      for (const auto& v : *it) {
        s.values.push_back(v.is_number() ? v.get<float>() : NAN);
      }
    }
    seg.shifts.push_back(std::move(s));
  }

  void changeVector(std::int64_t log_ns, const nlohmann::json& j) {
    if (phaseOf(j) != Segment::Kind::kTeach) {
      return;
    }
    Segment& seg = segmentFor(Segment::Kind::kTeach, log_ns);
    const std::int64_t ts = j.value("timestamp_ns", std::int64_t{0});
    seg.change_vector_ns.push_back(ts);
  }

  void thumbnail(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    const std::uint64_t index = seg.thumbnails_seen++;
    if (index % seg.thumbnail_stride != 0) {
      return;  // not kept
    }
    const std::size_t cap =
        seg.kind == Segment::Kind::kTeach ? kMaxTeachThumbnails : kMaxReplayThumbnails;
    if (seg.thumbnails.size() >= cap) {
      // Keep every other one (indices 0, 2·stride, …) and double the stride.
      std::size_t kept = 0;
      for (std::size_t i = 0; i < seg.thumbnails.size(); i += 2) {
        seg.thumbnails[kept++] = std::move(seg.thumbnails[i]);
      }
      seg.thumbnails.resize(kept);
      seg.thumbnail_stride *= 2;
      if (index % seg.thumbnail_stride != 0) {
        return;
      }
    }
    ThumbnailSample t;
    const nlohmann::json stamp = j.value("timestamp", nlohmann::json::object());
    t.timestamp_ns =
        stamp.value("sec", std::int64_t{0}) * 1'000'000'000 + stamp.value("nsec", std::int64_t{0});
    t.distance_m = j.value("distance_m", 0.0);
    t.sequence = j.value("sequence", std::int64_t{0});
    t.jpeg_base64 = j.value("data", std::string());
    seg.thumbnails.push_back(std::move(t));
  }

  void command(const nlohmann::json& j) {
    if (current_ < 0) {
      return;
    }
    Segment& seg = out_.segments[static_cast<std::size_t>(current_)];
    CommandSample c;
    c.timestamp_ns = j.value("timestamp_ns", std::int64_t{0});
    c.distance_m = seg.odometry.empty() ? 0.0 : seg.odometry.back().distance_m;
    c.linear_mps = j.value("linear_mps", 0.0);
    c.angular_radps = j.value("angular_radps", 0.0);
    c.source = j.value("source", std::string());
    seg.commands.push_back(std::move(c));
  }

  void groundTruth(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    GroundTruthSample g;
    g.timestamp_ns = j.value("timestamp_ns", std::int64_t{0});
    g.pose = poseOf(j.value("pose", nlohmann::json()));
    g.taught_pose = poseOf(j.value("taught_pose", nlohmann::json()));
    g.lateral_error_m = j.value("lateral_error_m", 0.0);
    g.heading_error_deg = j.value("heading_error_deg", 0.0);
    seg.ground_truth.push_back(g);
  }

  void fault(std::int64_t log_ns, const nlohmann::json& j) {
    const std::string kind = j.value("kind", std::string("?"));
    const bool active = j.value("active", false);
    FaultSpan* open_span = nullptr;
    for (FaultSpan& f : out_.faults) {
      if (f.kind == kind && !f.cleared) {
        open_span = &f;
      }
    }
    if (active && open_span == nullptr) {
      out_.faults.push_back(FaultSpan{kind, log_ns, log_ns, false, j.value("message", "")});
    } else if (!active && open_span != nullptr) {
      open_span->end_ns = log_ns;
      open_span->cleared = true;
    }
  }

  FlightLogData& out_;
  int current_ = -1;
  bool origin_set_ = false;
  PlanarPose origin_;
  double origin_distance_m_ = 0.0;
};

std::optional<std::string> openChecked(const std::filesystem::path& path, log::McapReader& reader) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return path.string() + ": no such file";
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    return path.string() + ": not a regular file";
  }
  if (auto e = reader.open(path)) {
    return e;
  }
  for (const auto& [id, channel] : reader.channels()) {
    if (std::find(kFlightLogTopics.begin(), kFlightLogTopics.end(), channel.topic) !=
        kFlightLogTopics.end()) {
      return std::nullopt;
    }
  }
  return path.string() +
         ": an MCAP file without flight-log channels (/odometry, /daemon/mode, "
         "/divs/drift_estimate, ...)";
}

}  // namespace

std::optional<std::string> checkFlightLog(const std::filesystem::path& path) {
  log::McapReader reader;
  return openChecked(path, reader);
}

std::optional<std::string> loadFlightLog(const std::filesystem::path& path, FlightLogData& out,
                                         const LoadProgress& progress) {
  log::McapReader reader;
  if (auto e = openChecked(path, reader)) {
    return e;
  }
  out = FlightLogData{};
  out.path = path;
  for (const log::McapMetadata& m : reader.metadata()) {
    auto& map = out.metadata[m.name];
    for (const auto& [k, v] : m.metadata) {
      map[k] = v;
    }
    if (m.name == "divs-sim" || m.name == "divsd") {
      out.program = m.name;
    }
  }
  const std::uint64_t total = reader.statistics() ? reader.statistics()->message_count : 0;
  if (reader.statistics()) {
    out.start_ns = static_cast<std::int64_t>(reader.statistics()->message_start_time_ns);
    out.end_ns = static_cast<std::int64_t>(reader.statistics()->message_end_time_ns);
  }
  Loader loader(out);
  bool first = true;
  std::uint64_t read = 0;
  auto error =
      reader.forEachMessage(log::McapReadOrder::kLogTime, [&](const log::McapMessageView& m) {
        const auto log_ns = static_cast<std::int64_t>(m.log_time_ns);
        if (first) {
          out.start_ns = log_ns;
          first = false;
        }
        out.end_ns = std::max(out.end_ns, log_ns);
        ++read;
        const std::string& topic = m.channel->topic;
        ++out.message_counts[topic];
        if (progress && read % 256 == 0) {
          progress(read, total);
        }
        if (topic == "/can/frames" || topic == "/control/wheel_setpoint" ||
            topic == "/divs/floor_vector" || m.channel->message_encoding != "json") {
          return true;  // counted only
        }
        const auto* text = reinterpret_cast<const char*>(m.data.data());
        const nlohmann::json j = nlohmann::json::parse(text, text + m.data.size(), nullptr, false);
        if (j.is_discarded() || !j.is_object()) {
          ++out.undecodable_messages;
          return true;
        }
        loader.message(topic, log_ns, j);
        return true;
      });
  out.message_count = read;
  if (progress) {
    progress(read, total);
  }
  if (error) {
    return error;
  }
  loader.finish();
  return std::nullopt;
}

double percentile(std::vector<float> values, double p) {
  if (values.empty()) {
    return 0.0;
  }
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(values.size()));
  const std::size_t index =
      std::min(values.size() - 1, static_cast<std::size_t>(std::max(1.0, rank)) - 1);
  return values[index];
}

}  // namespace divsnav::review
