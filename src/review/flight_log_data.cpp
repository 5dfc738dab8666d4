#include "divsnav/review/flight_log_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "divsnav/log/mcap_reader.h"

namespace divsnav::review {
namespace {

constexpr std::array<std::string_view, 15> kFlightLogTopics{"/odometry",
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
                                                            "/sim/ground_truth",
                                                            "/divs/change_image",
                                                            "/daemon/route"};

/// The field \a key of \a j as a T, or \a fallback when it is missing or of another type; a
/// number that is null (how JSON writers spell NaN and infinities) is NaN. Never throws (a
/// producer's NaN must not stop the report).
template <typename T>
T field(const nlohmann::json& j, const char* key, T fallback) {
  const auto it = j.find(key);
  if (it == j.end()) {
    return fallback;
  }
  if constexpr (std::is_same_v<T, bool>) {
    return it->is_boolean() ? it->template get<bool>() : fallback;
  } else if constexpr (std::is_floating_point_v<T>) {
    if (it->is_null()) {
      return std::numeric_limits<T>::quiet_NaN();
    }
    return it->is_number() ? it->template get<T>() : fallback;
  } else if constexpr (std::is_integral_v<T>) {
    if (it->is_number_integer()) {
      return it->template get<T>();
    }
    if (it->is_number_float() && std::isfinite(it->template get<double>())) {
      return static_cast<T>(it->template get<double>());
    }
    return fallback;
  } else {
    return it->is_string() ? it->template get<std::string>() : fallback;
  }
}

PlanarPose poseOf(const nlohmann::json& j) {
  PlanarPose p;
  if (j.is_object()) {
    p.x_m = field<double>(j, "x_m", 0.0);
    p.y_m = field<double>(j, "y_m", 0.0);
    p.theta_rad = field<double>(j, "theta_rad", 0.0);
  }
  return p;
}

std::int64_t foxgloveTimeNs(const nlohmann::json& j) {
  const nlohmann::json stamp = j.value("timestamp", nlohmann::json::object());
  if (!stamp.is_object()) {
    return 0;
  }
  return field<std::int64_t>(stamp, "sec", 0) * 1'000'000'000 +
         field<std::int64_t>(stamp, "nsec", 0);
}

/// Whether the next of a decimated series is kept: every stride-th one of those seen; when
/// \a kept is full, every other kept one is dropped and the stride doubles (bounded memory).
template <typename T>
bool keepNext(std::vector<T>& kept, std::uint64_t& seen, std::uint64_t& stride, std::size_t cap) {
  const std::uint64_t index = seen++;
  if (index % stride != 0) {
    return false;
  }
  if (kept.size() >= cap) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < kept.size(); i += 2, ++n) {
      if (n != i) {  // not onto itself: a self-move leaves a string empty
        kept[n] = std::move(kept[i]);
      }
    }
    kept.resize(n);
    stride *= 2;
    return index % stride == 0;
  }
  return true;
}

/// The distance in ns from \a t to the interval [a, b] (0 inside).
std::int64_t gapNs(std::int64_t t, std::int64_t a, std::int64_t b) {
  return t < a ? a - t : (t > b ? t - b : 0);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A route event belongs to the segment of its kind nearest in time (within this).
constexpr std::int64_t kRouteEventSlackNs = 5'000'000'000;

/// The loader's state between messages.
class Loader {
 public:
  explicit Loader(FlightLogData& out) : out_(out) {}

  /// \a blob: the "data" string of an image message, cut out of its JSON before parsing.
  void message(std::string_view topic, std::int64_t log_ns, const nlohmann::json& j,
               std::string_view blob = {}) {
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
      thumbnail(log_ns, j, blob);
    } else if (topic == "/divs/change_image") {
      changeImage(log_ns, j, blob);
    } else if (topic == "/daemon/route") {
      route(log_ns, j);
    } else if (topic == "/control/velocity_command") {
      command(j);
    } else if (topic == "/sim/ground_truth") {
      groundTruth(log_ns, j);
    } else if (topic == "/daemon/fault") {
      fault(log_ns, j);
    } else if (topic == "/daemon/loop_timing") {
      ++out_.loop_ticks;
      const auto c = field<double>(j, "capture_to_command_us", 0.0);
      if (c > 0.0) {
        out_.capture_to_command_us.push_back(static_cast<float>(c));
      }
      const auto late = field<double>(j, "wake_late_us", kNaN);
      if (std::isfinite(late) && late >= 0.0) {  // < 0: a send between periods, not a wake-up
        out_.wake_late_us.push_back(static_cast<float>(late));
      }
      out_.loop_overruns =
          std::max<std::uint64_t>(out_.loop_overruns, field<std::uint64_t>(j, "overruns", 0));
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
    assignRouteEvents();
    int last_teach = -1;
    for (std::size_t i = 0; i < out_.segments.size(); ++i) {
      Segment& seg = out_.segments[i];
      if (seg.kind == Segment::Kind::kTeach) {
        last_teach = static_cast<int>(i);
        continue;
      }
      if (seg.route.empty()) {
        seg.teach_segment = last_teach;  // no route events (older logs, divs-sim): as before
        continue;
      }
      seg.teach_segment = -1;
      for (std::size_t k = i; k-- > 0;) {
        const Segment& t = out_.segments[k];
        if (t.kind == Segment::Kind::kTeach && t.route == seg.route) {
          seg.teach_segment = static_cast<int>(k);
          break;
        }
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
    return field<std::string>(j, "phase", "") == "teach" ? Segment::Kind::kTeach
                                                         : Segment::Kind::kReplay;
  }

  /// Each route event to the segment of its kind nearest in time (a teach's events to a teach,
  /// replay_started to a replay); the segment's route is its events' route name.
  void assignRouteEvents() {
    for (const RouteEvent& e : out_.route_events) {
      const Segment::Kind kind =
          e.event.rfind("replay", 0) == 0 ? Segment::Kind::kReplay : Segment::Kind::kTeach;
      Segment* best = nullptr;
      std::int64_t best_gap = kRouteEventSlackNs + 1;
      for (Segment& seg : out_.segments) {
        const std::int64_t gap = gapNs(e.timestamp_ns, seg.start_ns, seg.end_ns);
        if (seg.kind == kind && gap < best_gap) {
          best_gap = gap;
          best = &seg;
        }
      }
      if (best != nullptr) {
        best->route_events.push_back(e);
        if (!e.route.empty()) {
          best->route = e.route;
        }
      }
    }
  }

  void mode(std::int64_t log_ns, const nlohmann::json& j) {
    const auto from = field<std::string>(j, "from", "");
    const auto to = field<std::string>(j, "to", "");
    const auto reason = field<std::string>(j, "reason", "");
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
    const auto d = field<double>(j, "distance_m", 0.0);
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
    o.timestamp_ns = field<std::int64_t>(j, "timestamp_ns", 0);
    o.distance_m = d - origin_distance_m_;
    o.pose = {c * dx + s * dy, -s * dx + c * dy,
              std::remainder(p.theta_rad - origin_.theta_rad, 2.0 * M_PI)};
    seg.odometry.push_back(o);
  }

  void estimate(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(Segment::Kind::kReplay, log_ns);
    EstimateSample e;
    e.timestamp_ns = field<std::int64_t>(j, "timestamp_ns", 0);
    e.is_estimate = field<std::string>(j, "status", "") == "estimate";
    e.use = field<std::string>(j, "use", "");
    e.shift_columns = field<int>(j, "shift_columns", 0);
    e.teach_index = field<int>(j, "teach_index", -1);
    e.confidence = field<double>(j, "confidence", 0.0);
    e.delta_theta_deg = field<double>(j, "delta_theta_deg", 0.0);
    e.delta_y_m = field<double>(j, "delta_y_m", 0.0);
    e.distance_m = field<double>(j, "distance_m", 0.0);
    seg.estimates.push_back(std::move(e));
  }

  void shift(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    ShiftSample s;
    s.timestamp_ns = field<std::int64_t>(j, "timestamp_ns", 0);
    s.teach_index = field<int>(j, "teach_index", -1);
    s.first_index = field<int>(j, "first_index", 0);
    s.distance_m = field<double>(j, "distance_m", 0.0);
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
    const auto ts = field<std::int64_t>(j, "timestamp_ns", 0);
    seg.change_vector_ns.push_back(ts);
    seg.change_vector_teach_index.push_back(field<int>(j, "teach_index", 0));
  }

  void thumbnail(std::int64_t log_ns, const nlohmann::json& j, std::string_view blob) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    const std::size_t cap =
        seg.kind == Segment::Kind::kTeach ? kMaxTeachThumbnails : kMaxReplayThumbnails;
    if (!keepNext(seg.thumbnails, seg.thumbnails_seen, seg.thumbnail_stride, cap)) {
      return;
    }
    ThumbnailSample t;
    t.timestamp_ns = foxgloveTimeNs(j);
    t.distance_m = field<double>(j, "distance_m", 0.0);
    t.sequence = field<std::int64_t>(j, "sequence", 0);
    t.jpeg_base64 = blob.empty() ? field<std::string>(j, "data", "") : std::string(blob);
    seg.thumbnails.push_back(std::move(t));
  }

  void changeImage(std::int64_t log_ns, const nlohmann::json& j, std::string_view blob) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    const std::size_t cap =
        seg.kind == Segment::Kind::kTeach ? kMaxTeachChangeImages : kMaxReplayChangeImages;
    if (!keepNext(seg.change_images, seg.change_images_seen, seg.change_image_stride, cap)) {
      return;
    }
    ChangeImageSample c;
    c.timestamp_ns = foxgloveTimeNs(j);
    c.distance_m = field<double>(j, "distance_m", 0.0);
    c.selection_index = field<std::int64_t>(j, "selection_index", -1);
    c.teach_index = field<int>(j, "teach_index", -1);
    c.sequence = field<std::int64_t>(j, "sequence", 0);
    c.width_px = field<int>(j, "width", 0);
    c.height_px = field<int>(j, "height", 0);
    c.pixels_base64 = blob.empty() ? field<std::string>(j, "data", "") : std::string(blob);
    seg.change_images.push_back(std::move(c));
  }

  void route(std::int64_t log_ns, const nlohmann::json& j) {
    RouteEvent e;
    e.timestamp_ns = log_ns;
    e.event = field<std::string>(j, "event", "");
    e.route = field<std::string>(j, "route", "");
    e.frames = field<std::int64_t>(j, "frames", 0);
    e.length_m = field<double>(j, "length_m", 0.0);
    e.complete = field<bool>(j, "complete", false);
    out_.route_events.push_back(std::move(e));
  }

  void command(const nlohmann::json& j) {
    if (current_ < 0) {
      return;
    }
    Segment& seg = out_.segments[static_cast<std::size_t>(current_)];
    CommandSample c;
    c.timestamp_ns = field<std::int64_t>(j, "timestamp_ns", 0);
    c.distance_m = seg.odometry.empty() ? 0.0 : seg.odometry.back().distance_m;
    c.linear_mps = field<double>(j, "linear_mps", 0.0);
    c.angular_radps = field<double>(j, "angular_radps", 0.0);
    c.source = field<std::string>(j, "source", "");
    seg.commands.push_back(std::move(c));
  }

  void groundTruth(std::int64_t log_ns, const nlohmann::json& j) {
    Segment& seg = segmentFor(phaseOf(j), log_ns);
    GroundTruthSample g;
    g.timestamp_ns = field<std::int64_t>(j, "timestamp_ns", 0);
    g.pose = poseOf(j.value("pose", nlohmann::json()));
    g.taught_pose = poseOf(j.value("taught_pose", nlohmann::json()));
    g.lateral_error_m = field<double>(j, "lateral_error_m", 0.0);
    g.heading_error_deg = field<double>(j, "heading_error_deg", 0.0);
    seg.ground_truth.push_back(g);
  }

  void fault(std::int64_t log_ns, const nlohmann::json& j) {
    const auto kind = field<std::string>(j, "kind", "?");
    const bool active = field<bool>(j, "active", false);
    FaultSpan* open_span = nullptr;
    for (FaultSpan& f : out_.faults) {
      if (f.kind == kind && !f.cleared) {
        open_span = &f;
      }
    }
    if (active && open_span == nullptr) {
      out_.faults.push_back(
          FaultSpan{kind, log_ns, log_ns, false, field<std::string>(j, "message", "")});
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
    if (m.name == "route") {  // one per route event: kept apart, not merged into one map
      out.route_metadata.emplace_back(m.metadata.begin(), m.metadata.end());
      continue;
    }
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
  std::string stripped;  // an image message's JSON without its "data" string, reused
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
        const std::string_view text(reinterpret_cast<const char*>(m.data.data()), m.data.size());
        std::string_view blob;
        nlohmann::json j;
        if (topic == "/camera/thumbnail" || topic == "/divs/change_image") {
          // Most of a log's bytes are these images' base64 "data": the JSON parser would
          // read them a character at a time, and most are not kept. Cut the string out
          // (base64 holds no quote or escape) and parse the rest.
          const std::size_t key = text.find(R"("data":")");
          const std::size_t begin = key == std::string_view::npos ? key : key + 8;
          const std::size_t end = begin == std::string_view::npos ? begin : text.find('"', begin);
          if (end != std::string_view::npos) {
            blob = text.substr(begin, end - begin);
            stripped.assign(text.substr(0, begin));
            stripped.append(text.substr(end));
            j = nlohmann::json::parse(stripped, nullptr, false);
          } else {
            j = nlohmann::json::parse(text, nullptr, false);
          }
        } else if (topic == "/divs/change_vector" &&
                   text.find(R"("phase":"replay")") != std::string_view::npos) {
          return true;  // counted only: the report uses the teach's change vectors
        } else {
          j = nlohmann::json::parse(text, nullptr, false);
        }
        if (j.is_discarded() || !j.is_object()) {
          ++out.undecodable_messages;
          return true;
        }
        try {
          loader.message(topic, log_ns, j, blob);
        } catch (const nlohmann::json::exception&) {
          ++out.undecodable_messages;  // a field of an unexpected shape: skipped, counted
        }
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

std::optional<std::int64_t> teachVectorTimeNs(const Segment& teach, int teach_index) {
  if (teach_index < 0) {
    return std::nullopt;
  }
  const bool indexed =
      std::any_of(teach.change_vector_teach_index.begin(), teach.change_vector_teach_index.end(),
                  [](int k) { return k != 0; });
  if (indexed) {
    for (std::size_t i = 0; i < teach.change_vector_teach_index.size(); ++i) {
      if (teach.change_vector_teach_index[i] == teach_index) {
        return teach.change_vector_ns[i];
      }
    }
    return std::nullopt;
  }
  if (teach.started_in_log &&
      static_cast<std::size_t>(teach_index) < teach.change_vector_ns.size()) {
    return teach.change_vector_ns[static_cast<std::size_t>(teach_index)];
  }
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
  return static_cast<double>(values[index]);
}

}  // namespace divsnav::review
