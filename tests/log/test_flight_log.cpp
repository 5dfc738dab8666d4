#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "divsnav/log/base64.h"
#include "divsnav/log/flight_log.h"
#include "divsnav/log/flight_record.h"
#include "divsnav/log/mcap_reader.h"
#include "scratch_dir.h"

namespace divsnav::log {
namespace {

namespace fs = std::filesystem;

/// A fresh directory per test (kept when the test failed).
class TempDir : public test::ScratchDir {
 public:
  TempDir() : ScratchDir("divsnav-flight-log") {}
};

// Everything a FlightLogFile read back: messages by topic as JSON.
struct ReadBack {
  std::map<std::string, std::vector<nlohmann::json>> by_topic;
  std::map<std::string, std::string> schema_of_topic;
  std::vector<McapMetadata> metadata;
  std::uint64_t statistics_messages = 0;
};

ReadBack readBack(const fs::path& path) {
  ReadBack out;
  McapReader reader;
  const auto error = reader.open(path);
  EXPECT_FALSE(error) << *error;
  if (error) {
    return out;
  }
  for (const auto& [id, channel] : reader.channels()) {
    const auto& schemas = reader.schemas();
    const auto it = schemas.find(channel.schema_id);
    out.schema_of_topic[channel.topic] = it == schemas.end() ? "" : it->second.name;
    EXPECT_EQ(channel.message_encoding, "json");
    if (it != schemas.end()) {
      EXPECT_EQ(it->second.encoding, "jsonschema");
      EXPECT_TRUE(nlohmann::json::accept(std::string(
          reinterpret_cast<const char*>(it->second.data.data()), it->second.data.size())));
    }
  }
  out.metadata = reader.metadata();
  out.statistics_messages = reader.statistics() ? reader.statistics()->message_count : 0;
  const auto iteration = reader.forEachMessage(McapReadOrder::kFile, [&](const McapMessageView& m) {
    out.by_topic[m.channel->topic].push_back(nlohmann::json::parse(
        std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size())));
    return true;
  });
  EXPECT_FALSE(iteration) << *iteration;
  return out;
}

// Drains \a queue into \a file.
void drain(FlightRecordQueue& queue, FlightLogFile& file) {
  std::span<const std::byte> record;
  while (queue.peek(record)) {
    const auto error = file.write(record);
    EXPECT_FALSE(error) << *error;
    queue.pop();
  }
}

std::vector<unsigned char> unbase64(const std::string& text) {
  std::vector<unsigned char> out;
  std::uint32_t bits = 0;
  int count = 0;
  for (const char c : text) {
    int v = -1;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    if (c == '+')
      v = 62;
    if (c == '/')
      v = 63;
    if (v < 0)
      continue;
    bits = (bits << 6) | static_cast<std::uint32_t>(v);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out.push_back(static_cast<unsigned char>((bits >> count) & 0xFF));
    }
  }
  return out;
}

TEST(Base64, RoundTripsEveryLengthAndRefusesWhatIsNotBase64) {
  // RFC 4648 §10's test vectors
  const std::vector<std::pair<std::string, std::string>> vectors{{"", ""},
                                                                 {"f", "Zg=="},
                                                                 {"fo", "Zm8="},
                                                                 {"foo", "Zm9v"},
                                                                 {"foob", "Zm9vYg=="},
                                                                 {"fooba", "Zm9vYmE="},
                                                                 {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : vectors) {
    const std::vector<std::uint8_t> bytes(plain.begin(), plain.end());
    EXPECT_EQ(encodeBase64(bytes.data(), bytes.size()), coded);
    EXPECT_EQ(decodeBase64(coded), bytes) << coded;
    EXPECT_EQ(unbase64(coded), std::vector<unsigned char>(plain.begin(), plain.end()));
  }
  // every byte value, through every length's padding
  std::vector<std::uint8_t> all(256);
  for (std::size_t i = 0; i < all.size(); ++i) {
    all[i] = static_cast<std::uint8_t>(255 - i);
  }
  for (std::size_t n = 250; n <= 256; ++n) {
    EXPECT_EQ(decodeBase64(encodeBase64(all.data(), n)),
              std::vector<std::uint8_t>(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n)));
  }
  EXPECT_FALSE(decodeBase64("Zm9v!"));
  EXPECT_FALSE(decodeBase64("Zg==Zg"));
}

TEST(FlightLogFile, EveryRecordTypeIsOneJsonMessageOnItsChannelWithItsSchema) {
  TempDir dir;
  const fs::path path = dir.path() / "log.mcap";
  // GIVEN records of every type, queued as the real-time threads queue them
  FlightRecordQueue queue(1 << 20);
  ASSERT_TRUE(queue.push(msg::Odometry{1'000, 1.25, msg::Pose2{0.5, -0.25, 0.125}}));
  msg::DriftEstimate estimate;
  estimate.timestamp_ns = 2'000;
  estimate.use = msg::FrameUse::kPushed;
  estimate.status = msg::EstimateStatus::kEstimate;
  estimate.shift_columns = -3;
  estimate.confidence = 0.75;
  estimate.delta_y_m = 0.0625;
  estimate.teach_index = 17;
  estimate.filter.lateral_m = -0.125;
  estimate.filter.heading_std_rad = 0.25;
  estimate.filter.shift = msg::FilterVerdict::kRejected;
  estimate.filter.ground = msg::FilterVerdict::kAccepted;
  estimate.filter.shift_mahalanobis2 = 16.5;
  estimate.filter.bias_rad_per_m = 0.0125;
  estimate.filter.bias_std_rad_per_m = 0.00390625;
  estimate.reference_distance_m = 2.75;
  ASSERT_TRUE(queue.push(estimate));
  ASSERT_TRUE(
      queue.push(msg::VelocityCommand{3'000, msg::Twist{0.3, -0.1}, msg::CommandSource::kSafety}));
  ASSERT_TRUE(queue.push(msg::WheelSetpoint{4'000, msg::WheelPair{2.5, 3.5}}));
  msg::ModeChange mode{5'000, msg::Mode::kIdle, msg::Mode::kReplaying, {}};
  std::strncpy(mode.reason, "replay start", sizeof mode.reason - 1);
  ASSERT_TRUE(queue.push(mode));
  msg::Fault fault{6'000'000'123, msg::FaultKind::kOdometryStale, true, {}};
  std::strncpy(fault.reason, "no encoder frame for 200 ms", sizeof fault.reason - 1);
  ASSERT_TRUE(queue.push(fault));
  ASSERT_TRUE(queue.push(msg::LoopTiming{7'000, 12'000, 450'000, 300'000, 2}));
  msg::CanFrameRecord can{8'000, 0x21, 3, false, false, true, {1, 2, 3, 0, 0, 0, 0, 0}};
  ASSERT_TRUE(queue.push(can));
  const std::vector<float> change{0.0F, 0.5F, 1.0F};
  VectorRecord head;
  head.selection_index = 9;
  head.phase = RecordPhase::kTeach;
  ASSERT_TRUE(queue.pushVector(RecordType::kChangeVector, 9'000, head, std::span(change)));
  const std::vector<double> shift{0.1, 0.9, 0.2};
  head.first_index = -1;
  head.teach_index = 4;
  head.phase = RecordPhase::kReplay;
  ASSERT_TRUE(queue.pushVector(RecordType::kShiftVector, 10'000, head, std::span(shift)));
  ASSERT_TRUE(queue.pushVector(RecordType::kFloorVector, 11'000, head, std::span(change)));
  std::vector<std::uint8_t> frame(64 * 48);
  for (std::size_t i = 0; i < frame.size(); ++i) {
    frame[i] = static_cast<std::uint8_t>(i * 7);
  }
  ASSERT_TRUE(
      queue.pushThumbnail(12'000, ImageRecord{}, core::ImageView{frame.data(), 64, 48, 64}, 4));
  msg::GroundTruth truth;
  truth.timestamp_ns = 13'000;
  truth.lateral_error_m = -0.125;
  truth.replay = true;
  ASSERT_TRUE(queue.push(truth));
  // a 3 × 2 change image of w = 7 (counts Σ B over the last 7 binary images)
  const std::vector<std::uint8_t> counts{0, 3, 6, 7, 7, 1};
  ChangeImageRecord change_head;
  change_head.selection_index = 40;
  change_head.teach_index = 31;
  change_head.phase = RecordPhase::kTeach;
  change_head.distance_m = 0.6;
  ASSERT_TRUE(queue.pushChangeImage(14'000, change_head, ChangeImageView{counts, 3, 2, 7}));
  msg::RouteEvent route;
  route.timestamp_ns = 15'000;
  route.kind = msg::RouteEvent::Kind::kTeachSaved;
  route.complete = true;
  std::strncpy(route.route, "hall-2", sizeof route.route - 1);
  route.frames = 250;
  route.length_m = 3.75;
  ASSERT_TRUE(queue.push(route));
  // AND a malformed record (sizes that disagree) among them
  std::vector<std::byte> bad = makeRecord(msg::Odometry{});
  bad.pop_back();
  // WHEN they are written to one file with metadata and it is closed
  FlightLogFile file;
  ASSERT_FALSE(file.open(path, {{"divsd", {{"version", "test"}}}}));
  drain(queue, file);
  EXPECT_FALSE(file.write(bad));
  EXPECT_EQ(file.malformedRecords(), 1u);
  ASSERT_FALSE(file.close());
  // THEN the file has one channel per type, each with its schema, and the values written
  const ReadBack r = readBack(path);
  EXPECT_EQ(r.statistics_messages, 15u);
  for (const RecordType type : allRecordTypes()) {
    const ChannelDescription* channel = channelOf(type);
    ASSERT_NE(channel, nullptr);
    EXPECT_EQ(r.schema_of_topic.at(std::string(channel->topic)), channel->schema_name);
    EXPECT_EQ(r.by_topic.at(std::string(channel->topic)).size(), 1u) << channel->topic;
  }
  const nlohmann::json& odo = r.by_topic.at("/odometry")[0];
  EXPECT_EQ(odo["distance_m"], 1.25);
  EXPECT_EQ(odo["pose"]["y_m"], -0.25);
  const nlohmann::json& est = r.by_topic.at("/divs/drift_estimate")[0];
  EXPECT_EQ(est["shift_columns"], -3);
  EXPECT_EQ(est["status"], "estimate");
  EXPECT_EQ(est["use"], "pushed");
  EXPECT_EQ(est["teach_index"], 17);
  EXPECT_EQ(est["filter"]["lateral_m"], -0.125);
  EXPECT_EQ(est["filter"]["heading_std_rad"], 0.25);
  EXPECT_EQ(est["filter"]["shift"], "rejected");
  EXPECT_EQ(est["filter"]["ground"], "accepted");
  EXPECT_EQ(est["filter"]["shift_mahalanobis2"], 16.5);
  EXPECT_EQ(est["filter"]["bias_rad_per_m"], 0.0125);
  EXPECT_EQ(est["filter"]["bias_std_rad_per_m"], 0.00390625);
  EXPECT_EQ(est["reference_distance_m"], 2.75);
  EXPECT_EQ(r.by_topic.at("/control/velocity_command")[0]["source"], "safety");
  EXPECT_EQ(r.by_topic.at("/control/wheel_setpoint")[0]["right_radps"], 3.5);
  EXPECT_EQ(r.by_topic.at("/daemon/mode")[0]["to"], "replaying");
  EXPECT_EQ(r.by_topic.at("/daemon/mode")[0]["reason"], "replay start");
  const nlohmann::json& log = r.by_topic.at("/daemon/fault")[0];
  EXPECT_EQ(log["level"], 4);
  EXPECT_EQ(log["kind"], "odometry_stale");
  EXPECT_EQ(log["timestamp"]["sec"], 6);
  EXPECT_EQ(log["timestamp"]["nsec"], 123);
  EXPECT_NE(log["message"].get<std::string>().find("no encoder frame"), std::string::npos);
  EXPECT_EQ(r.by_topic.at("/daemon/loop_timing")[0]["capture_to_command_us"], 450.0);
  EXPECT_EQ(r.by_topic.at("/can/frames")[0]["data"], nlohmann::json::array({1, 2, 3}));
  EXPECT_EQ(r.by_topic.at("/can/frames")[0]["direction"], "tx");
  EXPECT_EQ(r.by_topic.at("/divs/change_vector")[0]["values"],
            nlohmann::json::array({0.0, 0.5, 1.0}));
  EXPECT_EQ(r.by_topic.at("/divs/change_vector")[0]["phase"], "teach");
  EXPECT_EQ(r.by_topic.at("/divs/shift_vector")[0]["first_index"], -1);
  EXPECT_EQ(r.by_topic.at("/divs/shift_vector")[0]["values"][1], 0.9);
  // AND the thumbnail is a JPEG of the frame, every 4th pixel: 16 × 12
  const nlohmann::json& image = r.by_topic.at("/camera/thumbnail")[0];
  EXPECT_EQ(image["format"], "jpeg");
  const std::vector<unsigned char> jpeg = unbase64(image["data"].get<std::string>());
  ASSERT_GE(jpeg.size(), 4u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
  tjhandle decoder = tjInitDecompress();
  int width = 0;
  int height = 0;
  int subsampling = 0;
  int colorspace = 0;
  EXPECT_EQ(tjDecompressHeader3(decoder, jpeg.data(), jpeg.size(), &width, &height, &subsampling,
                                &colorspace),
            0);
  tjDestroy(decoder);
  EXPECT_EQ(width, 16);
  EXPECT_EQ(height, 12);
  EXPECT_EQ(r.by_topic.at("/sim/ground_truth")[0]["lateral_error_m"], -0.125);
  EXPECT_EQ(r.by_topic.at("/sim/ground_truth")[0]["phase"], "replay");
  // AND the change image is a mono8 foxglove.RawImage of C = count / w: round(255 · count / 7)
  const nlohmann::json& change_image = r.by_topic.at("/divs/change_image")[0];
  EXPECT_EQ(change_image["encoding"], "mono8");
  EXPECT_EQ(change_image["width"], 3);
  EXPECT_EQ(change_image["height"], 2);
  EXPECT_EQ(change_image["step"], 3);
  EXPECT_EQ(change_image["teach_index"], 31);
  EXPECT_EQ(change_image["selection_index"], 40);
  EXPECT_EQ(change_image["phase"], "teach");
  EXPECT_EQ(change_image["frame_id"], "teach_camera");
  EXPECT_EQ(unbase64(change_image["data"].get<std::string>()),
            (std::vector<unsigned char>{0, 109, 219, 255, 255, 36}));
  // AND the route event by name
  const nlohmann::json& route_event = r.by_topic.at("/daemon/route")[0];
  EXPECT_EQ(route_event["event"], "teach_saved");
  EXPECT_EQ(route_event["route"], "hall-2");
  EXPECT_EQ(route_event["frames"], 250);
  EXPECT_EQ(route_event["length_m"], 3.75);
  EXPECT_EQ(route_event["complete"], true);
  // AND the metadata is there
  ASSERT_EQ(r.metadata.size(), 1u);
  EXPECT_EQ(r.metadata[0].name, "divsd");
  EXPECT_EQ(r.metadata[0].metadata.at("version"), "test");
}

TEST(FlightRecordQueue, FramesLogChangeImagesEveryNthSelectedFrameAndTeachVectorIndices) {
  TempDir dir;
  // GIVEN a queue that logs a change image with every 3rd selected frame, 2 × 2 thumbnails
  FlightRecordQueue queue(1 << 20);
  queue.setFrameLogging({2, 3});
  std::vector<std::uint8_t> frame(4 * 4, 128);
  const core::ImageView image{frame.data(), 4, 4, 4};
  const std::vector<std::uint8_t> counts{1, 2, 3, 4};
  const ChangeImageView change{counts, 2, 2, 4};
  const std::vector<float> vector{0.25F, 0.75F};
  // WHEN a teach's selected frames 0 … 6 are logged, the first two without a vector (filling)
  for (std::uint64_t i = 0; i < 7; ++i) {
    const std::int64_t teach_index = i < 2 ? -1 : static_cast<std::int64_t>(i) - 2;
    queue.pushTeachFrame(static_cast<std::int64_t>(i) * 1000, 100 + i, i, teach_index, 0.01 * i,
                         image, i < 2 ? std::span<const float>{} : std::span(vector), change);
  }
  // AND replay frames 0 … 5, all estimates against teach vector 10 + i
  std::vector<double> shift{0.5, 1.0, 0.5};
  for (std::uint64_t i = 0; i < 6; ++i) {
    msg::DriftEstimate e;
    e.timestamp_ns = 100'000 + static_cast<std::int64_t>(i) * 1000;
    e.selection_index = i;
    e.use = msg::FrameUse::kPushed;
    e.status = msg::EstimateStatus::kEstimate;
    e.teach_index = 10 + i;
    queue.pushReplayFrame(e, 200 + i, image, vector, shift, {}, change);
  }
  FlightLogFile file;
  ASSERT_FALSE(file.open(dir.path() / "frames.mcap", {}));
  drain(queue, file);
  ASSERT_FALSE(file.close());
  const ReadBack r = readBack(dir.path() / "frames.mcap");
  // THEN every frame has its thumbnail; the teach's vectors carry their route index
  EXPECT_EQ(r.by_topic.at("/camera/thumbnail").size(), 13u);
  std::vector<int> teach_indices;
  for (const nlohmann::json& v : r.by_topic.at("/divs/change_vector")) {
    if (v["phase"] == "teach") {
      teach_indices.push_back(v["teach_index"].get<int>());
    }
  }
  EXPECT_EQ(teach_indices, (std::vector<int>{0, 1, 2, 3, 4}));
  // AND change images come with selected frames 0, 3, 6 of the teach (0 has no vector yet: none)
  // and 0, 3 of the replay, with the teach vector each is (teach) or was compared with (replay)
  std::vector<std::pair<std::string, int>> images;
  for (const nlohmann::json& c : r.by_topic.at("/divs/change_image")) {
    images.emplace_back(c["phase"].get<std::string>(), c["teach_index"].get<int>());
    EXPECT_EQ(c["selection_index"].get<int>() % 3, 0) << c.dump();
  }
  EXPECT_EQ(images, (std::vector<std::pair<std::string, int>>{
                        {"teach", 1}, {"teach", 4}, {"replay", 10}, {"replay", 13}}));
}

TEST(FlightRecordQueue, ATimeOffsetShiftsTheRecordAndTheMessageTime) {
  // GIVEN a queue whose records are shifted by 5 s (a replay logged after its teach)
  FlightRecordQueue queue(4096);
  queue.setTimeOffset(5'000'000'000);
  ASSERT_TRUE(queue.push(msg::Odometry{1'000, 0.5, {}}));
  const std::vector<float> values{1.0F};
  ASSERT_TRUE(
      queue.pushVector(RecordType::kChangeVector, 2'000, VectorRecord{}, std::span(values)));
  // THEN both the record's time and the message's own timestamp_ns moved
  std::span<const std::byte> record;
  ASSERT_TRUE(queue.peek(record));
  RecordHeader header;
  std::memcpy(&header, record.data(), sizeof header);
  msg::Odometry odo;
  std::memcpy(&odo, record.data() + sizeof header, sizeof odo);
  EXPECT_EQ(header.timestamp_ns, 5'000'001'000);
  EXPECT_EQ(odo.timestamp_ns, 5'000'001'000);
  EXPECT_EQ(odo.distance_m, 0.5);
  queue.pop();
  ASSERT_TRUE(queue.peek(record));
  std::memcpy(&header, record.data(), sizeof header);
  EXPECT_EQ(header.timestamp_ns, 5'000'002'000);
}

TEST(FlightRecordQueue, AFullQueueDropsAndCountsNeverBlocks) {
  // GIVEN a queue with room for a few odometry records only
  FlightRecordQueue queue(256);
  int accepted = 0;
  for (int k = 0; k < 20; ++k) {
    accepted += queue.push(msg::Odometry{k, 0.0, {}}) ? 1 : 0;
  }
  // THEN the rest were dropped and counted
  EXPECT_GT(accepted, 0);
  EXPECT_LT(accepted, 20);
  EXPECT_EQ(queue.dropped(), static_cast<std::uint64_t>(20 - accepted));
}

SegmentedFlightLogOptions segmentOptions(const fs::path& dir) {
  SegmentedFlightLogOptions o;
  o.directory = dir;
  o.segment_duration_ns = 1'000'000'000;
  o.writer.chunk_size_bytes = 4096;
  return o;
}

std::vector<std::string> names(const std::vector<fs::path>& paths) {
  std::vector<std::string> out;
  for (const fs::path& p : paths) {
    out.push_back(p.filename().string());
  }
  return out;
}

TEST(SegmentedFlightLog, RotatesIntoFinalizedSegmentsEachReadableAlone) {
  TempDir dir;
  // GIVEN a log whose segments last 1 s, a segment a crash left open (no footer), and one the
  // crash caught between its footer and its rename
  { std::ofstream(dir.path() / "divsd-00000007-20261221T000000Z.mcap.open") << "no footer"; }
  {
    FlightLogFile complete;
    ASSERT_FALSE(complete.open(dir.path() / "divsd-00000006-20261221T000000Z.mcap.open", {}));
    ASSERT_FALSE(complete.write(makeRecord(msg::Odometry{-5, 0.0, {}})));
    ASSERT_FALSE(complete.close());
  }
  SegmentedFlightLog log;
  ASSERT_FALSE(log.open(segmentOptions(dir.path()), {{"divsd", {{"k", "v"}}}}, 0));
  // WHEN 3.5 s of odometry at 100 Hz is written
  for (int k = 0; k < 350; ++k) {
    const std::int64_t t = k * 10'000'000LL;
    log.write(makeRecord(msg::Odometry{t, 0.01 * k, {}}), t);
  }
  EXPECT_TRUE(log.status().writing);
  std::vector<fs::path> segments = log.finalize(3'500'000'000);
  // THEN the crash's unreadable segment is gone, its complete one kept as a finalized segment,
  // and four new finalized segments hold every message once, numbered after them, each a
  // complete file with the metadata
  EXPECT_FALSE(fs::exists(dir.path() / "divsd-00000007-20261221T000000Z.mcap.open"));
  EXPECT_FALSE(fs::exists(dir.path() / "divsd-00000006-20261221T000000Z.mcap.open"));
  ASSERT_EQ(segments.size(), 5u) << ::testing::PrintToString(names(segments));
  EXPECT_EQ(segments.front().filename(), "divsd-00000006-20261221T000000Z.mcap");
  EXPECT_EQ(readBack(segments.front()).by_topic.at("/odometry").size(), 1u);
  segments.erase(segments.begin());
  EXPECT_NE(segments.front().filename().string().find("divsd-00000007-"), std::string::npos)
      << "numbered after the kept one (the removed one's number is free again)";
  std::size_t total = 0;
  double last_distance = -1.0;
  for (const fs::path& p : segments) {
    EXPECT_EQ(p.extension(), ".mcap");
    const ReadBack r = readBack(p);
    ASSERT_EQ(r.metadata.size(), 1u);
    for (const nlohmann::json& m : r.by_topic.at("/odometry")) {
      EXPECT_GT(m["distance_m"].get<double>(), last_distance);
      last_distance = m["distance_m"].get<double>();
      ++total;
    }
  }
  EXPECT_EQ(total, 350u);
  EXPECT_EQ(log.status().messages, 350u);
  EXPECT_EQ(log.status().segments, 5u);
  // AND no open segment is left behind after finalize
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().extension(), ".mcap") << entry.path();
  }
}

TEST(SegmentedFlightLog, MetadataSetDuringARunGoesIntoTheOpenSegmentAndEveryLaterOne) {
  TempDir dir;
  // GIVEN a log with 1 s segments, its start metadata, and a segment open
  SegmentedFlightLog log;
  ASSERT_FALSE(log.open(segmentOptions(dir.path()), {{"divsd", {{"k", "v"}}}}, 0));
  log.write(makeRecord(msg::Odometry{0, 0.0, {}}), 0);
  // WHEN a route's metadata is set, then replaced by a newer one a segment later
  log.setMetadata("route", {{"route", "a"}, {"event", "teach_started"}}, 100);
  log.write(makeRecord(msg::Odometry{1'200'000'000, 0.1, {}}), 1'200'000'000);
  log.setMetadata("route", {{"route", "a"}, {"event", "teach_saved"}}, 1'300'000'000);
  log.write(makeRecord(msg::Odometry{2'400'000'000, 0.2, {}}), 2'400'000'000);
  const std::vector<fs::path> segments = log.finalize(2'500'000'000);
  ASSERT_EQ(segments.size(), 3u) << ::testing::PrintToString(names(segments));
  // THEN the segment open at the time holds it, and every later one starts with the newest
  const auto events = [](const fs::path& p) {
    std::vector<std::string> out;
    for (const McapMetadata& m : readBack(p).metadata) {
      out.push_back(m.name + (m.name == "route" ? ":" + m.metadata.at("event") : ""));
    }
    return out;
  };
  EXPECT_EQ(events(segments[0]), (std::vector<std::string>{"divsd", "route:teach_started"}));
  EXPECT_EQ(events(segments[1]),
            (std::vector<std::string>{"divsd", "route:teach_started", "route:teach_saved"}));
  EXPECT_EQ(events(segments[2]), (std::vector<std::string>{"divsd", "route:teach_saved"}));
}

TEST(SegmentedFlightLog, TheQuotaRemovesTheOldestSegmentsFirst) {
  TempDir dir;
  // GIVEN a log with a quota of about three segments
  SegmentedFlightLogOptions options = segmentOptions(dir.path());
  SegmentedFlightLog probe;
  ASSERT_FALSE(probe.open(options, {}, 0));
  for (int k = 0; k < 100; ++k) {
    probe.write(makeRecord(msg::Odometry{k * 10'000'000LL, 0.0, {}}), k * 10'000'000LL);
  }
  const std::vector<fs::path> one = probe.finalize(1'000'000'000);
  ASSERT_EQ(one.size(), 1u);
  const std::uint64_t segment_bytes = fs::file_size(one[0]);
  probe.close();
  fs::remove(one[0]);
  options.quota_bytes = segment_bytes * 3 + segment_bytes / 2;
  SegmentedFlightLog log;
  ASSERT_FALSE(log.open(options, {}, 0));
  // WHEN ten segments' worth is written
  for (int k = 0; k < 1000; ++k) {
    log.write(makeRecord(msg::Odometry{k * 10'000'000LL, 0.0, {}}), k * 10'000'000LL);
  }
  const std::vector<fs::path> segments = log.finalize(10'000'000'000);
  // THEN only the newest three remain, and they stay under the quota
  ASSERT_EQ(segments.size(), 3u) << ::testing::PrintToString(names(segments));
  EXPECT_NE(segments.back().filename().string().find("divsd-00000009-"), std::string::npos);
  std::uint64_t total = 0;
  for (const fs::path& p : segments) {
    total += fs::file_size(p);
  }
  EXPECT_LE(total, options.quota_bytes);
}

TEST(SegmentedFlightLog, OldSegmentsGoUnlessTheyHoldTheCurrentRun) {
  TempDir dir;
  SegmentedFlightLogOptions options = segmentOptions(dir.path());
  options.keep_ns = 60'000'000'000;  // one minute
  SegmentedFlightLog log;
  ASSERT_FALSE(log.open(options, {}, 0));
  // GIVEN two segments, the first written "two minutes ago"
  log.write(makeRecord(msg::Odometry{0, 0.0, {}}), 0);
  std::vector<fs::path> segments = log.finalize(1);
  ASSERT_EQ(segments.size(), 1u);
  fs::last_write_time(segments[0], fs::file_time_type::clock::now() - std::chrono::minutes(2));
  // WHEN a run starts, and a segment of it is finalized and then ages past the limit as well
  log.markRunStart();
  log.write(makeRecord(msg::Odometry{2, 0.0, {}}), 2);
  segments = log.finalize(3);
  ASSERT_EQ(segments.size(), 1u) << "the old one went at the last finalize";
  const fs::path run_segment = segments[0];
  // THEN while the run lasts its segment stays, however long it takes
  log.tick(20'000'000'000);
  EXPECT_TRUE(fs::exists(run_segment));
  // AND once the run has ended, its segment ages like any other
  log.markRunEnd();
  fs::last_write_time(run_segment, fs::file_time_type::clock::now() - std::chrono::minutes(2));
  log.tick(40'000'000'000);
  EXPECT_FALSE(fs::exists(run_segment));
}

TEST(SegmentedFlightLog, AFailedWriteDropsTheSegmentReportsItAndRetriesLater) {
  TempDir dir;
  SegmentedFlightLogOptions options = segmentOptions(dir.path());
  options.retry_ns = 2'000'000'000;
  SegmentedFlightLog log;
  ASSERT_FALSE(log.open(options, {}, 0));
  log.write(makeRecord(msg::Odometry{0, 0.0, {}}), 0);
  ASSERT_TRUE(log.status().writing);
  // GIVEN the log's directory gone (its disk unusable: the next segment cannot be created)
  (void)log.finalize(1);
  fs::remove_all(dir.path());
  std::ofstream(dir.path()) << "a file where the directory was";
  // WHEN records keep coming
  for (int k = 0; k < 10; ++k) {
    log.write(makeRecord(msg::Odometry{k * 100'000'000LL, 0.0, {}}), 2 + k * 100'000'000LL);
  }
  // THEN the log says why it is not writing and counts what it lost; it never throws or stops
  EXPECT_FALSE(log.status().writing);
  EXPECT_FALSE(log.status().error.empty());
  EXPECT_EQ(log.status().lost_records, 10u);
  // AND once the directory is back and the retry time has come, it writes again
  fs::remove(dir.path());
  fs::create_directories(dir.path());
  log.write(makeRecord(msg::Odometry{3'000'000'000, 0.0, {}}), 3'000'000'000);
  EXPECT_TRUE(log.status().writing);
  EXPECT_FALSE(log.status().error.empty()) << "until a segment is finalized on the disk";
  EXPECT_EQ(log.finalize(3'000'000'001).size(), 1u);
  EXPECT_TRUE(log.status().error.empty());
}

}  // namespace
}  // namespace divsnav::log
