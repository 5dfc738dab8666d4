// The flight log's channels: one per record type, each with its JSON schema, and the JSON
// encoding of every record. Field names are the msg:: structs' (units in the names); enums are
// written as their spelling. Thumbnails become foxglove.CompressedImage (JPEG through
// libturbojpeg), faults foxglove.Log (with the fault's own fields beside the standard ones).
#include "flight_log_json.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "divsnav/log/base64.h"

namespace divsnav::log {
namespace {

// A schema object with the given properties (each "name": {…} text).
std::string objectSchema(std::string_view title, std::string_view description,
                         std::string_view properties) {
  std::string out = R"({"$schema":"https://json-schema.org/draft/2020-12/schema","title":")";
  out += title;
  out += R"(","description":")";
  out += description;
  out += R"(","type":"object","properties":{)";
  out += properties;
  out += "}}";
  return out;
}

constexpr std::string_view kPose =
    R"({"type":"object","description":"odometry frame; metres, radians, counter-clockwise",)"
    R"("properties":{"x_m":{"type":"number"},"y_m":{"type":"number"},)"
    R"("theta_rad":{"type":"number"}}})";
constexpr std::string_view kDriftFilter =
    R"({"type":"object","description":"continuous mode's drift filter after the estimate before )"
    R"(this one; all zero and none when it does not steer","properties":{)"
    R"("heading_rad":{"type":"number","description":"heading error, + = turned left"},)"
    R"("lateral_m":{"type":"number","description":"lateral offset, + = left of the path"},)"
    R"("heading_std_rad":{"type":"number"},"lateral_std_m":{"type":"number"},)"
    R"("bias_rad_per_m":{"type":"number","description":"odometry heading drift, rad/m, + = left"},)"
    R"("bias_std_rad_per_m":{"type":"number"},)"
    R"("shift":{"type":"string","description":"none|accepted|rejected"},)"
    R"("ground":{"type":"string","description":"none|accepted|rejected"},)"
    R"("shift_mahalanobis2":{"type":"number"},"ground_mahalanobis2":{"type":"number"}}})";
constexpr std::string_view kFoxgloveTime =
    R"({"type":"object","properties":{"sec":{"type":"integer","minimum":0},)"
    R"("nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";

// A property schema of JSON type \a type with \a description. (Built with append(): GCC 12
// warns falsely (-Wrestrict) on chains of std::string operator+.)
std::string typed(std::string_view type, std::string_view description) {
  std::string out = R"({"type":")";
  out.append(type).append(R"(","description":")").append(description).append("\"}");
  return out;
}
std::string num(std::string_view unit) {
  return typed("number", unit);
}
std::string intg(std::string_view unit) {
  return typed("integer", unit);
}
std::string str(std::string_view what) {
  return typed("string", what);
}
std::string boolean(std::string_view what) {
  return typed("boolean", what);
}
std::string prop(std::string_view name, std::string_view schema, bool last = false) {
  std::string out = "\"";
  out.append(name).append("\":").append(schema);
  if (!last) {
    out += ',';
  }
  return out;
}

std::string vectorSchema(std::string_view title, std::string_view what) {
  return objectSchema(
      title, what,
      prop("timestamp_ns", intg("capture time of the frame, ns")) +
          prop("phase", str("teach or replay")) +
          prop("selection_index", intg("selected frames before this one since the start")) +
          prop("teach_index", intg("teach: the route's vector; replay: the one compared with")) +
          prop("first_index", intg("index of values[0] (shift vectors: -m, columns)")) +
          prop("distance_m", num("odometry distance since the start, m")) +
          prop("values", R"({"type":"array","items":{"type":"number"}})", true));
}

constexpr std::size_t kRecordTypes = 15;

struct Channels {
  std::array<std::string, kRecordTypes> schemas;
  std::array<ChannelDescription, kRecordTypes> descriptions;
};

const Channels& channels() {
  static const Channels c = [] {
    Channels out;
    const std::string ts = prop("timestamp_ns", intg("monotonic clock, ns"));
    out.schemas[0] = objectSchema("divsnav.msg.Odometry", "wheel-encoder dead reckoning",
                                  ts + prop("distance_m", num("path length travelled, m")) +
                                      prop("pose", std::string(kPose), true));
    out.schemas[1] = objectSchema(
        "divsnav.msg.DriftEstimate", "the estimation stage's output for one camera frame",
        ts + prop("selection_index", intg("selected frames before this one")) +
            prop("time_zero_epoch", intg("")) +
            prop("use",
                 str("not_running|refused|skipped|discarded_maneuver|discarded_turn|pushed")) +
            prop("status", str("filling|no_estimate|estimate")) +
            prop("low_confidence", boolean("the low-confidence fault is raised")) +
            prop("teach_index", intg("corresponding teach vector")) +
            prop("shift_columns", intg("selected shift s, columns")) +
            prop("confidence", num("0..1")) + prop("delta_theta_deg", num("deg, + = left")) +
            prop("delta_y_m", num("m, + = left of the path")) +
            prop("distance_m", num("since the replay start, m")) +
            prop("pose", std::string(kPose)) + prop("reference_offset_rad", num("rad")) +
            prop("reference_distance_m", num("mean distance of the change image's frames, m")) +
            prop("ground_valid", boolean("")) +
            prop("ground_lateral_m", num("look-ahead lateral offset, m, + = left")) +
            prop("ground_confidence", num("0..1")) + prop("ground_reference_rad", num("rad")) +
            prop("ground_lookahead_m", num("m")) + prop("filter", std::string(kDriftFilter), true));
    out.schemas[2] = objectSchema("divsnav.msg.VelocityCommand", "a body velocity command",
                                  ts + prop("linear_mps", num("m/s")) +
                                      prop("angular_radps", num("rad/s, + = left")) +
                                      prop("source", str("replay|operator|safety"), true));
    out.schemas[3] =
        objectSchema("divsnav.msg.WheelSetpoint", "wheel set-points sent to the motor controller",
                     ts + prop("left_radps", num("rad/s, + = forward")) +
                         prop("right_radps", num("rad/s, + = forward"), true));
    out.schemas[4] = objectSchema("divsnav.msg.ModeChange", "a mode transition",
                                  ts + prop("from", str("idle|teaching|replaying|paused|fault")) +
                                      prop("to", str("idle|teaching|replaying|paused|fault")) +
                                      prop("reason", str(""), true));
    out.schemas[5] = objectSchema(
        "foxglove.Log", "a fault raised or cleared (foxglove.Log, with the fault's fields)",
        prop("timestamp", std::string(kFoxgloveTime)) +
            prop("level", intg("0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal")) +
            prop("message", str("")) + prop("name", str("")) + prop("file", str("")) +
            prop("line", intg("")) + prop("kind", str("fault kind")) +
            prop("active", boolean("raised (true) or cleared")) +
            prop("timestamp_ns", intg("ns"), true));
    out.schemas[6] = objectSchema(
        "divsnav.msg.LoopTiming", "one tick of the command loop",
        ts + prop("wake_late_us", num("us after the deadline; < 0: a send between periods")) +
            prop("capture_to_command_us", num("us, 0: no new estimate")) +
            prop("estimation_us", num("us")) + prop("overruns", intg("periods missed"), true));
    out.schemas[7] =
        objectSchema("divsnav.msg.CanFrameRecord", "a CAN frame on the bus",
                     ts + prop("id", intg("identifier")) + prop("extended", boolean("29-bit id")) +
                         prop("error", boolean("error frame")) + prop("direction", str("rx|tx")) +
                         prop("data", R"({"type":"array","items":{"type":"integer"}})", true));
    out.schemas[8] = vectorSchema("divsnav.ChangeVector", "a change vector (eq. 8), one per bin");
    out.schemas[9] = vectorSchema("divsnav.ShiftVector", "a shift vector S(-m)..S(m) (eq. 10)");
    out.schemas[10] = vectorSchema("divsnav.FloorVector", "a floor profile, one value per bin");
    out.schemas[11] =
        objectSchema("foxglove.CompressedImage", "a selected camera frame, downsampled",
                     prop("timestamp", std::string(kFoxgloveTime)) + prop("frame_id", str("")) +
                         prop("data", R"({"type":"string","contentEncoding":"base64"})") +
                         prop("format", str("jpeg"), true));
    out.schemas[12] =
        objectSchema("divsnav.msg.GroundTruth", "the simulator's true pose and its errors",
                     ts + prop("phase", str("teach or replay")) + prop("pose", std::string(kPose)) +
                         prop("taught_pose", std::string(kPose)) +
                         prop("lateral_error_m", num("m, + = left of the taught path")) +
                         prop("heading_error_deg", num("deg"), true));
    out.schemas[13] = objectSchema(
        "foxglove.RawImage", "a DiVS change image C (eq. 6), sampled: 255 = changed in all w",
        prop("timestamp", std::string(kFoxgloveTime)) + prop("frame_id", str("")) +
            prop("width", intg("px")) + prop("height", intg("px")) +
            prop("encoding", str("mono8")) + prop("step", intg("bytes per row")) +
            prop("data", R"({"type":"string","contentEncoding":"base64"})") +
            prop("phase", str("teach or replay")) +
            prop("selection_index", intg("selected frames before this one since the start")) +
            prop("teach_index", intg("teach: the route's vector; replay: the one compared with")) +
            prop("distance_m", num("odometry distance since the start, m")) +
            prop("sequence", intg("the frame's driver sequence number"), true));
    out.schemas[14] = objectSchema(
        "divsnav.msg.RouteEvent", "a route's teach began or ended, or its replay began",
        ts + prop("event", str("teach_started|teach_saved|teach_failed|replay_started")) +
            prop("route", str("the route's name")) +
            prop("frames", intg("selected frames in the route")) +
            prop("length_m", num("the route's length, m")) +
            prop("complete", boolean("the route is whole (not cut short)"), true));
    const std::array<std::pair<std::string_view, std::string_view>, kRecordTypes> names{{
        {msg::Odometry::kTopic, "divsnav.msg.Odometry"},
        {msg::DriftEstimate::kTopic, "divsnav.msg.DriftEstimate"},
        {msg::VelocityCommand::kTopic, "divsnav.msg.VelocityCommand"},
        {msg::WheelSetpoint::kTopic, "divsnav.msg.WheelSetpoint"},
        {msg::ModeChange::kTopic, "divsnav.msg.ModeChange"},
        {msg::Fault::kTopic, "foxglove.Log"},
        {msg::LoopTiming::kTopic, "divsnav.msg.LoopTiming"},
        {msg::CanFrameRecord::kTopic, "divsnav.msg.CanFrameRecord"},
        {VectorRecord::kChangeTopic, "divsnav.ChangeVector"},
        {VectorRecord::kShiftTopic, "divsnav.ShiftVector"},
        {VectorRecord::kFloorTopic, "divsnav.FloorVector"},
        {ImageRecord::kTopic, "foxglove.CompressedImage"},
        {msg::GroundTruth::kTopic, "divsnav.msg.GroundTruth"},
        {ChangeImageRecord::kTopic, "foxglove.RawImage"},
        {msg::RouteEvent::kTopic, "divsnav.msg.RouteEvent"},
    }};
    for (std::size_t i = 0; i < names.size(); ++i) {
      out.descriptions[i] = ChannelDescription{names[i].first, names[i].second, out.schemas[i]};
    }
    return out;
  }();
  return c;
}

constexpr std::array<RecordType, kRecordTypes> kAllTypes{
    RecordType::kOdometry,      RecordType::kDriftEstimate, RecordType::kVelocityCommand,
    RecordType::kWheelSetpoint, RecordType::kModeChange,    RecordType::kFault,
    RecordType::kLoopTiming,    RecordType::kCanFrame,      RecordType::kChangeVector,
    RecordType::kShiftVector,   RecordType::kFloorVector,   RecordType::kFrameThumbnail,
    RecordType::kGroundTruth,   RecordType::kChangeImage,   RecordType::kRouteEvent};

std::string_view spell(msg::FrameUse use) {
  switch (use) {
    case msg::FrameUse::kNotRunning:
      return "not_running";
    case msg::FrameUse::kRefused:
      return "refused";
    case msg::FrameUse::kSkipped:
      return "skipped";
    case msg::FrameUse::kDiscardedManeuver:
      return "discarded_maneuver";
    case msg::FrameUse::kDiscardedTurn:
      return "discarded_turn";
    case msg::FrameUse::kPushed:
      return "pushed";
  }
  return "?";
}
std::string_view spell(msg::FilterVerdict verdict) {
  switch (verdict) {
    case msg::FilterVerdict::kNone:
      return "none";
    case msg::FilterVerdict::kAccepted:
      return "accepted";
    case msg::FilterVerdict::kRejected:
      return "rejected";
  }
  return "?";
}

nlohmann::json filterState(const msg::DriftFilterState& f) {
  return {{"heading_rad", f.heading_rad},
          {"lateral_m", f.lateral_m},
          {"heading_std_rad", f.heading_std_rad},
          {"lateral_std_m", f.lateral_std_m},
          {"bias_rad_per_m", f.bias_rad_per_m},
          {"bias_std_rad_per_m", f.bias_std_rad_per_m},
          {"shift", spell(f.shift)},
          {"ground", spell(f.ground)},
          {"shift_mahalanobis2", f.shift_mahalanobis2},
          {"ground_mahalanobis2", f.ground_mahalanobis2}};
}

std::string_view spell(msg::EstimateStatus status) {
  switch (status) {
    case msg::EstimateStatus::kFilling:
      return "filling";
    case msg::EstimateStatus::kNoEstimate:
      return "no_estimate";
    case msg::EstimateStatus::kEstimate:
      return "estimate";
  }
  return "?";
}
std::string_view spell(msg::CommandSource source) {
  switch (source) {
    case msg::CommandSource::kReplay:
      return "replay";
    case msg::CommandSource::kOperator:
      return "operator";
    case msg::CommandSource::kSafety:
      return "safety";
  }
  return "?";
}
std::string_view spell(RecordPhase phase) {
  return phase == RecordPhase::kTeach ? "teach" : "replay";
}

nlohmann::json pose(const msg::Pose2& p) {
  return {{"x_m", p.x_m}, {"y_m", p.y_m}, {"theta_rad", p.theta_rad}};
}
nlohmann::json foxgloveTime(std::int64_t ns) {
  const std::int64_t t = ns < 0 ? 0 : ns;
  return {{"sec", t / 1'000'000'000}, {"nsec", t % 1'000'000'000}};
}
// A fixed-size C string field (NUL-terminated, or full).
std::string text(const char* s, std::size_t capacity) {
  return {s, strnlen(s, capacity)};
}

template <typename T>
bool load(std::span<const std::byte> payload, T& out) {
  if (payload.size() != sizeof(T)) {
    return false;
  }
  std::memcpy(&out, payload.data(), sizeof(T));
  return true;
}

bool encodeMessage(RecordType type, std::span<const std::byte> payload, nlohmann::json& j) {
  switch (type) {
    case RecordType::kOdometry: {
      msg::Odometry m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns}, {"distance_m", m.distance_m}, {"pose", pose(m.pose)}};
      return true;
    }
    case RecordType::kDriftEstimate: {
      msg::DriftEstimate m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"selection_index", m.selection_index},
           {"time_zero_epoch", m.time_zero_epoch},
           {"use", spell(m.use)},
           {"status", spell(m.status)},
           {"low_confidence", m.low_confidence},
           {"teach_index", m.teach_index},
           {"shift_columns", m.shift_columns},
           {"confidence", m.confidence},
           {"delta_theta_deg", m.delta_theta_deg},
           {"delta_y_m", m.delta_y_m},
           {"distance_m", m.distance_m},
           {"pose", pose(m.pose)},
           {"reference_offset_rad", m.reference_offset_rad},
           {"reference_distance_m", m.reference_distance_m},
           {"ground_valid", m.ground_valid},
           {"ground_lateral_m", m.ground_lateral_m},
           {"ground_confidence", m.ground_confidence},
           {"ground_reference_rad", m.ground_reference_rad},
           {"ground_lookahead_m", m.ground_lookahead_m},
           {"filter", filterState(m.filter)}};
      return true;
    }
    case RecordType::kVelocityCommand: {
      msg::VelocityCommand m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"linear_mps", m.twist.linear_mps},
           {"angular_radps", m.twist.angular_radps},
           {"source", spell(m.source)}};
      return true;
    }
    case RecordType::kWheelSetpoint: {
      msg::WheelSetpoint m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"left_radps", m.wheel_speed_radps.left},
           {"right_radps", m.wheel_speed_radps.right}};
      return true;
    }
    case RecordType::kModeChange: {
      msg::ModeChange m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"from", msg::toString(m.from)},
           {"to", msg::toString(m.to)},
           {"reason", text(m.reason, sizeof(m.reason))}};
      return true;
    }
    case RecordType::kFault: {
      msg::Fault m;
      if (!load(payload, m)) {
        return false;
      }
      const std::string kind(msg::toString(m.kind));
      const std::string reason = text(m.reason, sizeof(m.reason));
      j = {{"timestamp", foxgloveTime(m.timestamp_ns)},
           {"level", m.active ? 4 : 2},
           {"message", kind + (m.active ? " raised: " : " cleared: ") + reason},
           {"name", "divsd"},
           {"file", ""},
           {"line", 0},
           {"kind", kind},
           {"active", m.active},
           {"timestamp_ns", m.timestamp_ns}};
      return true;
    }
    case RecordType::kLoopTiming: {
      msg::LoopTiming m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"wake_late_us", static_cast<double>(m.wake_late_ns) * 1e-3},
           {"capture_to_command_us", static_cast<double>(m.capture_to_command_ns) * 1e-3},
           {"estimation_us", static_cast<double>(m.estimation_ns) * 1e-3},
           {"overruns", m.overruns}};
      return true;
    }
    case RecordType::kCanFrame: {
      msg::CanFrameRecord m;
      if (!load(payload, m)) {
        return false;
      }
      nlohmann::json data = nlohmann::json::array();
      for (std::uint8_t i = 0; i < m.dlc && i < 8; ++i) {
        data.push_back(m.data[i]);
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"id", m.id},
           {"extended", m.extended},
           {"error", m.error},
           {"direction", m.transmitted ? "tx" : "rx"},
           {"data", std::move(data)}};
      return true;
    }
    case RecordType::kGroundTruth: {
      msg::GroundTruth m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"phase", m.replay ? "replay" : "teach"},
           {"pose", pose(m.pose)},
           {"taught_pose", pose(m.taught_pose)},
           {"lateral_error_m", m.lateral_error_m},
           {"heading_error_deg", m.heading_error_deg}};
      return true;
    }
    case RecordType::kRouteEvent: {
      msg::RouteEvent m;
      if (!load(payload, m)) {
        return false;
      }
      j = {{"timestamp_ns", m.timestamp_ns},
           {"event", msg::toString(m.kind)},
           {"route", text(m.route, sizeof(m.route))},
           {"frames", m.frames},
           {"length_m", m.length_m},
           {"complete", m.complete}};
      return true;
    }
    case RecordType::kChangeVector:
    case RecordType::kShiftVector:
    case RecordType::kFloorVector:
    case RecordType::kFrameThumbnail:
    case RecordType::kChangeImage:
      return false;  // encodeRecord() handles these
  }
  return false;
}

template <typename Value>
bool encodeVector(std::int64_t timestamp_ns, std::span<const std::byte> payload,
                  nlohmann::json& j) {
  VectorRecord head;
  if (payload.size() < sizeof(VectorRecord)) {
    return false;
  }
  std::memcpy(&head, payload.data(), sizeof(VectorRecord));
  if (payload.size() != sizeof(VectorRecord) + head.count * sizeof(Value)) {
    return false;
  }
  nlohmann::json values = nlohmann::json::array();
  const std::byte* p = payload.data() + sizeof(VectorRecord);
  for (std::uint32_t i = 0; i < head.count; ++i) {
    Value v;
    std::memcpy(&v, p + i * sizeof(Value), sizeof(Value));
    values.push_back(v);
  }
  j = {{"timestamp_ns", timestamp_ns},
       {"phase", spell(head.phase)},
       {"selection_index", head.selection_index},
       {"teach_index", head.teach_index},
       {"first_index", head.first_index},
       {"distance_m", head.distance_m},
       {"values", std::move(values)}};
  return true;
}

}  // namespace

const ChannelDescription* channelOf(RecordType type) {
  const auto index = static_cast<std::size_t>(type) - 1;
  if (index >= kAllTypes.size()) {
    return nullptr;
  }
  return &channels().descriptions[index];
}

std::span<const RecordType> allRecordTypes() {
  return kAllTypes;
}

bool encodeRecord(std::span<const std::byte> record, JpegEncoder& jpeg, RecordType& type,
                  std::int64_t& timestamp_ns, std::string& json) {
  RecordHeader header;
  if (record.size() < sizeof(RecordHeader)) {
    return false;
  }
  std::memcpy(&header, record.data(), sizeof(RecordHeader));
  const std::span<const std::byte> payload = record.subspan(sizeof(RecordHeader));
  if (payload.size() != header.payload_bytes || channelOf(header.type) == nullptr) {
    return false;
  }
  type = header.type;
  timestamp_ns = header.timestamp_ns;
  nlohmann::json j;
  switch (header.type) {
    case RecordType::kChangeVector:
    case RecordType::kFloorVector:
      if (!encodeVector<float>(header.timestamp_ns, payload, j)) {
        return false;
      }
      break;
    case RecordType::kShiftVector:
      if (!encodeVector<double>(header.timestamp_ns, payload, j)) {
        return false;
      }
      break;
    case RecordType::kFrameThumbnail: {
      ImageRecord head;
      if (payload.size() < sizeof(ImageRecord)) {
        return false;
      }
      std::memcpy(&head, payload.data(), sizeof(ImageRecord));
      const std::size_t pixels = std::size_t{head.width_px} * head.height_px;
      if (pixels == 0 || payload.size() != sizeof(ImageRecord) + pixels) {
        return false;
      }
      std::string data;
      if (!jpeg.encode(reinterpret_cast<const std::uint8_t*>(payload.data() + sizeof(ImageRecord)),
                       head.width_px, head.height_px, 80, data)) {
        return false;
      }
      j = {{"timestamp", foxgloveTime(header.timestamp_ns)},
           {"frame_id", head.phase == RecordPhase::kTeach ? "teach_camera" : "camera"},
           {"data", std::move(data)},
           {"format", "jpeg"},
           {"sequence", head.sequence},
           {"distance_m", head.distance_m},
           {"phase", spell(head.phase)}};
      break;
    }
    case RecordType::kChangeImage: {
      ChangeImageRecord head;
      if (payload.size() < sizeof(ChangeImageRecord)) {
        return false;
      }
      std::memcpy(&head, payload.data(), sizeof(ChangeImageRecord));
      const std::size_t pixels = std::size_t{head.width_px} * head.height_px;
      if (pixels == 0 || head.window_frames == 0 ||
          payload.size() != sizeof(ChangeImageRecord) + pixels) {
        return false;
      }
      // C = count / w as mono8: 255 where every one of the last w binary images changed.
      std::string gray(pixels, '\0');
      const auto* counts =
          reinterpret_cast<const std::uint8_t*>(payload.data() + sizeof(ChangeImageRecord));
      const unsigned w = head.window_frames;
      for (std::size_t i = 0; i < pixels; ++i) {
        gray[i] = static_cast<char>(std::min(255U, (counts[i] * 255U + w / 2) / w));
      }
      j = {{"timestamp", foxgloveTime(header.timestamp_ns)},
           {"frame_id", head.phase == RecordPhase::kTeach ? "teach_camera" : "camera"},
           {"width", head.width_px},
           {"height", head.height_px},
           {"encoding", "mono8"},
           {"step", head.width_px},
           {"data", encodeBase64(reinterpret_cast<const std::uint8_t*>(gray.data()), pixels)},
           {"phase", spell(head.phase)},
           {"selection_index", head.selection_index},
           {"teach_index", head.teach_index},
           {"distance_m", head.distance_m},
           {"sequence", head.sequence}};
      break;
    }
    default:
      if (!encodeMessage(header.type, payload, j)) {
        return false;
      }
      break;
  }
  json = j.dump();
  return true;
}

}  // namespace divsnav::log
