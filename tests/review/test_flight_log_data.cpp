// FlightLogData: a flight log written here message by message (the JSON fields of
// src/log/flight_log_json.cpp) is split into teach and replay segments by /daemon/mode (a pause
// does not split a replay), odometry is made relative to each segment's start, faults become
// spans, loop timing gives percentiles, CAN frames are counted; a log that starts inside a
// replay (a dump with --since) still gets its replay.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "divsnav/log/base64.h"
#include "divsnav/log/mcap_writer.h"
#include "divsnav/review/flight_log_data.h"
#include "divsnav/review/report_html.h"
#include "scratch_dir.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace divsnav::review {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

class LogBuilder {
 public:
  explicit LogBuilder(const fs::path& path) {
    EXPECT_FALSE(writer_.open(path));
    EXPECT_FALSE(writer_.addMetadata("divsd", {{"program", "divsd"}}));
  }
  void add(const std::string& topic, std::int64_t t_ns, json j) {
    if (!ids_.count(topic)) {
      ids_[topic] = *writer_.addChannel(0, topic, "json");
    }
    if (!j.contains("timestamp_ns")) {
      j["timestamp_ns"] = t_ns;
    }
    const std::string text = j.dump();
    EXPECT_FALSE(writer_.write(ids_[topic], static_cast<std::uint64_t>(t_ns),
                               static_cast<std::uint64_t>(t_ns), text.data(), text.size()));
  }
  void mode(std::int64_t t_ns, const std::string& from, const std::string& to,
            const std::string& reason) {
    add("/daemon/mode", t_ns, {{"from", from}, {"to", to}, {"reason", reason}});
  }
  void metadata(const std::string& name, const std::map<std::string, std::string>& map) {
    EXPECT_FALSE(writer_.addMetadata(name, log::McapStringMap(map.begin(), map.end())));
  }
  void close() { EXPECT_FALSE(writer_.close()); }

 private:
  log::McapWriter writer_;
  std::map<std::string, std::uint16_t> ids_;
};

json pose(double x, double y, double theta) {
  return {{"x_m", x}, {"y_m", y}, {"theta_rad", theta}};
}

json estimate(int shift, int teach_index, double distance_m) {
  return {{"use", "pushed"},        {"status", "estimate"},
          {"shift_columns", shift}, {"teach_index", teach_index},
          {"confidence", 0.5},      {"delta_theta_deg", 1.0},
          {"delta_y_m", 0.02},      {"distance_m", distance_m}};
}

json route(const std::string& event, const std::string& name, int frames = 0,
           double length_m = 0.0) {
  return {{"event", event},
          {"route", name},
          {"frames", frames},
          {"length_m", length_m},
          {"complete", event == "teach_saved"}};
}

json stamp(std::int64_t t) {
  return {{"sec", t / kS}, {"nsec", t % kS}};
}

/// A /divs/change_image message of 4 × 2 pixels, all \a value.
json changeImage(std::int64_t t, const std::string& phase, int teach_index, double distance_m,
                 std::uint8_t value) {
  const std::vector<std::uint8_t> pixels(8, value);
  return {{"timestamp", stamp(t)},
          {"frame_id", phase == "teach" ? "teach_camera" : "camera"},
          {"width", 4},
          {"height", 2},
          {"encoding", "mono8"},
          {"step", 4},
          {"data", log::encodeBase64(pixels.data(), pixels.size())},
          {"phase", phase},
          {"selection_index", teach_index + 2},
          {"teach_index", teach_index},
          {"distance_m", distance_m},
          {"sequence", 100 + teach_index}};
}

json thumbnail(std::int64_t t, const std::string& phase, double distance_m) {
  return {{"timestamp", stamp(t)},
          {"phase", phase},
          {"data", "/9j/AA"},
          {"format", "jpeg"},
          {"distance_m", distance_m}};
}

/// The quoted values after \a prefix in \a text, in order.
std::vector<std::string> valuesAfter(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  for (std::size_t at = text.find(prefix); at != std::string::npos;
       at = text.find(prefix, at + 1)) {
    const std::size_t begin = at + prefix.size();
    out.push_back(text.substr(begin, text.find('"', begin) - begin));
  }
  return out;
}

class FlightLogDataTest : public ::testing::Test {
 protected:
  const divsnav::test::ScratchDir scratch_{"divs-review-data"};
  const fs::path path_ = scratch_ / "log.mcap";
};

TEST_F(FlightLogDataTest, SegmentsModesFaultsAndTiming) {
  {
    LogBuilder b(path_);
    b.mode(1 * kS, "idle", "teaching", "teach start");
    b.add("/odometry", 1100 * kS / 1000, {{"distance_m", 10.0}, {"pose", pose(1, 1, M_PI / 2)}});
    b.add("/divs/change_vector", 1150 * kS / 1000,
          {{"phase", "teach"}, {"selection_index", 0}, {"values", {1.0, 2.0}}});
    b.add("/camera/thumbnail", 1150 * kS / 1000,
          {{"timestamp", {{"sec", 1}, {"nsec", 150'000'000}}},
           {"phase", "teach"},
           {"data", "/9j/AA"},
           {"distance_m", 0.2}});
    b.add("/odometry", 1200 * kS / 1000, {{"distance_m", 10.5}, {"pose", pose(1, 1.5, M_PI / 2)}});
    b.mode(2 * kS, "teaching", "idle", "teach stop");
    b.add("/odometry", 2500 * kS / 1000, {{"distance_m", 11.0}, {"pose", pose(0, 0, 0)}});
    b.mode(3 * kS, "idle", "replaying", "replay start");
    b.add("/divs/drift_estimate", 3500 * kS / 1000, estimate(4, 0, 0.3));
    b.add("/daemon/fault", 3600 * kS / 1000,
          {{"kind", "camera_stale"}, {"active", true}, {"message", "camera_stale raised: x"}});
    b.add("/daemon/fault", 3800 * kS / 1000, {{"kind", "camera_stale"}, {"active", false}});
    for (int i = 0; i < 4; ++i) {
      b.add("/daemon/loop_timing", 3 * kS + i * kS / 10,
            {{"capture_to_command_us", 100.0 * i}, {"wake_late_us", 5.0}, {"overruns", 0}});
      b.add("/can/frames", 3 * kS + i * kS / 10 + 1, {{"id", 1}, {"data", {1, 2}}});
    }
    b.mode(4 * kS, "replaying", "paused", "button");
    b.add("/control/velocity_command", 4200 * kS / 1000,
          {{"linear_mps", 0.0}, {"angular_radps", 0.0}, {"source", "safety"}});
    b.mode(4500 * kS / 1000, "paused", "replaying", "button");
    b.add("/divs/drift_estimate", 4700 * kS / 1000, estimate(-2, 0, 0.4));
    b.mode(5 * kS, "replaying", "idle", "the route's end was reached");
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  EXPECT_EQ(d.program, "divsd");
  EXPECT_EQ(d.start_ns, 1 * kS);
  EXPECT_EQ(d.end_ns, 5 * kS);
  ASSERT_EQ(d.segments.size(), 2U) << "a pause does not split the replay";
  const Segment& teach = d.segments[0];
  EXPECT_EQ(teach.kind, Segment::Kind::kTeach);
  EXPECT_TRUE(teach.started_in_log);
  EXPECT_EQ(teach.start_ns, 1 * kS);
  EXPECT_EQ(teach.end_ns, 2 * kS);
  EXPECT_EQ(teach.end_reason, "idle: teach stop");
  ASSERT_EQ(teach.odometry.size(), 2U) << "the odometry while idle belongs to no segment";
  // Relative to the first pose (1, 1, 90°): 0.5 m along +y is 0.5 m straight ahead.
  EXPECT_NEAR(teach.odometry[1].pose.x_m, 0.5, 1e-12);
  EXPECT_NEAR(teach.odometry[1].pose.y_m, 0.0, 1e-12);
  EXPECT_NEAR(teach.odometry[1].pose.theta_rad, 0.0, 1e-12);
  EXPECT_NEAR(teach.odometry[1].distance_m, 0.5, 1e-12);
  EXPECT_EQ(teach.change_vector_ns, (std::vector<std::int64_t>{1150 * kS / 1000}));
  ASSERT_EQ(teach.thumbnails.size(), 1U);
  EXPECT_EQ(teach.thumbnails[0].timestamp_ns, 1150 * kS / 1000);

  const Segment& replay = d.segments[1];
  EXPECT_EQ(replay.kind, Segment::Kind::kReplay);
  EXPECT_EQ(replay.teach_segment, 0);
  EXPECT_EQ(replay.start_ns, 3 * kS);
  EXPECT_EQ(replay.end_ns, 5 * kS);
  ASSERT_EQ(replay.estimates.size(), 2U);
  EXPECT_TRUE(replay.estimates[1].is_estimate);
  EXPECT_EQ(replay.estimates[1].shift_columns, -2);
  EXPECT_EQ(replay.commands.size(), 1U);

  ASSERT_EQ(d.modes.size(), 6U);
  EXPECT_EQ(d.modes[3].mode, "paused");
  EXPECT_EQ(d.modes[3].start_ns, 4 * kS);
  EXPECT_EQ(d.modes[3].end_ns, 4500 * kS / 1000);
  ASSERT_EQ(d.faults.size(), 1U);
  EXPECT_EQ(d.faults[0].kind, "camera_stale");
  EXPECT_TRUE(d.faults[0].cleared);
  EXPECT_EQ(d.faults[0].start_ns, 3600 * kS / 1000);
  EXPECT_EQ(d.faults[0].end_ns, 3800 * kS / 1000);

  EXPECT_EQ(d.loop_ticks, 4U);
  ASSERT_EQ(d.capture_to_command_us.size(), 3U) << "ticks without a new estimate (0) left out";
  EXPECT_DOUBLE_EQ(percentile(d.capture_to_command_us, 0.5), 200.0);
  EXPECT_DOUBLE_EQ(percentile(d.capture_to_command_us, 1.0), 300.0);
  EXPECT_EQ(d.message_counts.at("/can/frames"), 4U);
  EXPECT_EQ(d.message_counts.at("/daemon/mode"), 6U);
  EXPECT_EQ(d.message_count, 24U);  // 6 modes, 3 odometry, 4 + 4 timing and CAN, 7 others
}

TEST_F(FlightLogDataTest, ALogThatStartsInsideAReplayStillHasItsReplay) {
  {
    LogBuilder b(path_);
    b.add("/odometry", 1 * kS, {{"distance_m", 5.0}, {"pose", pose(0, 0, 0)}});
    b.add("/divs/drift_estimate", 2 * kS, estimate(1, 7, 2.0));
    b.add("/odometry", 3 * kS, {{"distance_m", 6.0}, {"pose", pose(1, 0, 0)}});
    b.add("/daemon/fault", 3 * kS, {{"kind", "odometry_stale"}, {"active", true}});
    b.mode(4 * kS, "replaying", "idle", "stop");
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 1U);
  EXPECT_EQ(d.segments[0].kind, Segment::Kind::kReplay);
  EXPECT_FALSE(d.segments[0].started_in_log);
  EXPECT_EQ(d.segments[0].start_ns, 2 * kS);
  EXPECT_EQ(d.segments[0].end_ns, 4 * kS);
  EXPECT_EQ(d.segments[0].teach_segment, -1);
  EXPECT_EQ(d.segments[0].odometry.size(), 1U);
  // The mode before the first change is the change's "from", from the log's start.
  ASSERT_EQ(d.modes.size(), 2U);
  EXPECT_EQ(d.modes[0].mode, "replaying");
  EXPECT_EQ(d.modes[0].start_ns, 1 * kS);
  ASSERT_EQ(d.faults.size(), 1U);
  EXPECT_FALSE(d.faults[0].cleared);
  EXPECT_EQ(d.faults[0].end_ns, 4 * kS) << "never cleared: active to the log's end";
}

TEST_F(FlightLogDataTest, ALongReplayKeepsABoundedEvenlySpacedSetOfThumbnails) {
  {
    LogBuilder b(path_);
    b.mode(0, "idle", "replaying", "replay start");
    for (int i = 0; i < 1000; ++i) {
      const std::int64_t t = (i + 1) * kS / 100;
      b.add("/camera/thumbnail", t,
            {{"timestamp", {{"sec", t / kS}, {"nsec", t % kS}}},
             {"phase", "replay"},
             {"sequence", i},
             {"data", "/9j/AA"}});
    }
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 1U);
  const Segment& replay = d.segments[0];
  EXPECT_EQ(replay.thumbnails_seen, 1000U);
  EXPECT_LE(replay.thumbnails.size(), kMaxReplayThumbnails);
  // 256 kept, then every 2nd, then every 4th: 0, 4, …, 996.
  EXPECT_EQ(replay.thumbnail_stride, 4U);
  ASSERT_EQ(replay.thumbnails.size(), 250U);
  for (std::size_t i = 0; i < replay.thumbnails.size(); ++i) {
    EXPECT_EQ(replay.thumbnails[i].sequence, static_cast<std::int64_t>(4 * i));
  }
}

TEST_F(FlightLogDataTest, RefusesFilesThatAreNotFlightLogs) {
  EXPECT_TRUE(checkFlightLog(path_));  // missing
  {
    LogBuilder b(path_);
    b.add("/not/a/flight/log", 1, json::object());
    b.close();
  }
  const auto error = checkFlightLog(path_);
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("without flight-log channels"), std::string::npos) << *error;
  FlightLogData d;
  EXPECT_TRUE(loadFlightLog(path_, d));
}

/// A teach of route \a name from \a t0 (10 vectors, teach_index 0..9 at \a d0 + 0.1·k m; a
/// change image at every 3rd vector, pixel value 10·k), its route events around it.
void teach(LogBuilder& b, std::int64_t t0, const std::string& name, double d0) {
  b.add("/daemon/route", t0, route("teach_started", name));
  b.mode(t0, "idle", "teaching", "teach start");
  for (int k = 0; k < 10; ++k) {
    const std::int64_t t = t0 + (k + 1) * kS / 20;
    b.add("/divs/change_vector", t,
          {{"phase", "teach"},
           {"selection_index", k + 2},
           {"teach_index", k},
           {"distance_m", d0 + 0.1 * k},
           {"values", {1.0, 2.0}}});
    b.add("/camera/thumbnail", t, thumbnail(t, "teach", d0 + 0.1 * k));
    b.add("/odometry", t, {{"distance_m", d0 + 0.1 * k}, {"pose", pose(0.1 * k, 0.0, 0.0)}});
    if (k % 3 == 0) {
      b.add("/divs/change_image", t,
            changeImage(t, "teach", k, d0 + 0.1 * k, static_cast<std::uint8_t>(10 * k)));
    }
  }
  b.mode(t0 + kS, "teaching", "idle", "teach stop");
  b.add("/daemon/route", t0 + kS + 1, route("teach_saved", name, 10, 0.9));
}

/// A replay of route \a name from \a t0: 10 estimates, the k-th paired with teach vector k at
/// 0.1·k m, each with a thumbnail and a change image.
void replay(LogBuilder& b, std::int64_t t0, const std::string& name) {
  if (!name.empty()) {
    b.add("/daemon/route", t0, route("replay_started", name, 10, 0.9));
  }
  b.mode(t0, "idle", "replaying", "replay start");
  for (int k = 0; k < 10; ++k) {
    const std::int64_t t = t0 + (k + 1) * kS / 20;
    b.add("/divs/drift_estimate", t, estimate(1, k, 0.1 * k));
    b.add("/camera/thumbnail", t, thumbnail(t, "replay", 0.1 * k));
    b.add("/odometry", t, {{"distance_m", 0.1 * k}, {"pose", pose(0.1 * k, 0.01 * k, 0.0)}});
    b.add("/divs/change_image", t, changeImage(t, "replay", k, 0.1 * k, 200));
  }
  b.mode(t0 + kS, "replaying", "idle", "the route's end was reached");
}

TEST_F(FlightLogDataTest, AReplayIsPairedWithTheTeachOfItsRouteNotTheLatestTeach) {
  {
    LogBuilder b(path_);
    teach(b, 1 * kS, "A", 0.0);
    teach(b, 3 * kS, "B", 100.0);  // a newer route, taught after A
    replay(b, 5 * kS, "A");
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 3U);
  EXPECT_EQ(d.segments[0].route, "A");
  EXPECT_EQ(d.segments[1].route, "B");
  EXPECT_EQ(d.segments[2].route, "A");
  EXPECT_EQ(d.segments[2].teach_segment, 0) << "route A's teach, not the teach before it (B)";
  ASSERT_EQ(d.route_events.size(), 5U);
  ASSERT_EQ(d.segments[0].route_events.size(), 2U);
  EXPECT_EQ(d.segments[0].route_events[1].event, "teach_saved");
  EXPECT_EQ(d.segments[0].route_events[1].frames, 10);
  ASSERT_EQ(d.segments[0].change_images.size(), 4U);
  EXPECT_EQ(d.segments[0].change_images[1].teach_index, 3);
  EXPECT_EQ(d.segments[0].change_images[1].width_px, 4);

  const std::string html = renderReportHtml(d);
  const std::size_t table = html.find("id=\"fig-thumbnails-1\"");
  ASSERT_NE(table, std::string::npos);
  const std::string strip = html.substr(table, html.find("</table>", table) - table);
  // Teach frames from route A (0 … 0.9 m), never from B (100 m and beyond).
  const std::vector<std::string> teach_at = valuesAfter(strip, "data-teach-distance-m=\"");
  const std::vector<std::string> replay_at = valuesAfter(strip, "data-replay-distance-m=\"");
  ASSERT_EQ(teach_at.size(), 8U);
  ASSERT_EQ(replay_at.size(), 8U);
  for (std::size_t i = 0; i < teach_at.size(); ++i) {
    EXPECT_NEAR(std::stod(teach_at[i]), std::stod(replay_at[i]), 1e-9) << i;
  }
  // Each replay change image beside the logged teach change image nearest by teach_index
  // (0, 3, 6, 9 are logged): the pairings are estimates 0, 1, 2, 3, 5, 6, 7, 9.
  const std::vector<std::string> teach_change = valuesAfter(strip, "data-teach-change-index=\"");
  EXPECT_EQ(teach_change, (std::vector<std::string>{"0", "0", "3", "3", "6", "6", "6", "9"}));
  EXPECT_NE(strip.find("teach #6, 0.60 m"), std::string::npos) << strip;
  EXPECT_EQ(strip.find("100.60 m"), std::string::npos) << strip;
  EXPECT_EQ(valuesAfter(strip, "src=\"data:image/jpeg;base64,/9j/").size(), 32U)
      << "8 replay and 8 teach frames, 8 replay and 8 teach change images";
  EXPECT_EQ(strip.find("missing"), std::string::npos);
  EXPECT_NE(html.find("id=\"replay-1-teach\">teach 1<"), std::string::npos);
  EXPECT_NE(html.find("<title>teach_saved: B</title>"), std::string::npos) << "the timeline";
  EXPECT_NE(html.find("<title>replay_started: A</title>"), std::string::npos);
  // Fig. 12's convention: the teach dashed (blue), the replay solid (red).
  EXPECT_NE(html.find("stroke=\"#1f77b4\" stroke-width=\"2.00\" stroke-dasharray"),
            std::string::npos);
  EXPECT_EQ(html.find("stroke=\"#d62728\" stroke-width=\"1.50\" stroke-dasharray"),
            std::string::npos);
}

TEST_F(FlightLogDataTest, AReplayWhoseRoutesTeachIsNotInTheLogHasNoTeachColumn) {
  {
    LogBuilder b(path_);
    teach(b, 1 * kS, "B", 100.0);
    replay(b, 3 * kS, "A");
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 2U);
  EXPECT_EQ(d.segments[1].teach_segment, -1);
  const std::string html = renderReportHtml(d);
  EXPECT_NE(html.find("its teach (route A) is not in this log"), std::string::npos);
  EXPECT_NE(html.find("(its teach is not in this log)"), std::string::npos);
  EXPECT_EQ(html.find("100.00 m"), std::string::npos) << "nothing of route B's teach is shown";
}

TEST_F(FlightLogDataTest, WithoutRouteEventsAReplayIsPairedWithTheTeachBeforeIt) {
  {
    LogBuilder b(path_);
    teach(b, 1 * kS, "A", 0.0);
    replay(b, 3 * kS, "");
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 2U);
  EXPECT_EQ(d.segments[0].route, "A") << "teach_started names the teach";
  EXPECT_TRUE(d.segments[1].route.empty());
  EXPECT_EQ(d.segments[1].teach_segment, 0) << "no replay_started: the teach before it";
}

TEST_F(FlightLogDataTest, TeachVectorsAreFoundByTheirTeachIndexEvenInALogStartingInsideTheTeach) {
  // A dump that starts inside a teach (no mode change into it): vectors 40 … 49.
  {
    LogBuilder b(path_);
    for (int k = 40; k < 50; ++k) {
      b.add("/divs/change_vector", k * kS / 10,
            {{"phase", "teach"}, {"teach_index", k}, {"values", {1.0}}});
    }
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 1U);
  const Segment& t = d.segments[0];
  EXPECT_FALSE(t.started_in_log);
  EXPECT_EQ(teachVectorTimeNs(t, 45), std::optional<std::int64_t>(45 * kS / 10));
  EXPECT_EQ(teachVectorTimeNs(t, 3), std::nullopt) << "not logged: not the 3rd logged one";
  EXPECT_EQ(teachVectorTimeNs(t, -1), std::nullopt);

  // An older log: every teach vector has teach_index 0; the k-th of a teach begun in the log.
  Segment legacy;
  legacy.change_vector_ns = {10, 20, 30};
  legacy.change_vector_teach_index = {0, 0, 0};
  EXPECT_EQ(teachVectorTimeNs(legacy, 1), std::nullopt) << "begun before the log: unknown";
  legacy.started_in_log = true;
  EXPECT_EQ(teachVectorTimeNs(legacy, 1), std::optional<std::int64_t>(20));
  EXPECT_EQ(teachVectorTimeNs(legacy, 3), std::nullopt);
}

TEST_F(FlightLogDataTest, ChangeImagesAreKeptInBoundedMemory) {
  {
    LogBuilder b(path_);
    b.mode(0, "idle", "teaching", "teach start");
    for (int k = 0; k < 3000; ++k) {
      const std::int64_t t = (k + 1) * kS / 100;
      b.add("/divs/change_image", t, changeImage(t, "teach", k, 0.01 * k, 1));
    }
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 1U);
  const Segment& t = d.segments[0];
  EXPECT_EQ(t.change_images_seen, 3000U);
  EXPECT_EQ(t.change_image_stride, 2U);
  ASSERT_EQ(t.change_images.size(), 1500U);
  EXPECT_EQ(t.change_images[10].teach_index, 20);
}

TEST_F(FlightLogDataTest, NullNumbersAndFieldsOfTheWrongTypeDoNotStopTheReport) {
  {
    LogBuilder b(path_);
    b.mode(1 * kS, "idle", "replaying", "replay start");
    json e = estimate(2, 0, 0.5);
    e["confidence"] = nullptr;  // how a JSON writer spells NaN
    e["delta_y_m"] = "not a number";
    b.add("/divs/drift_estimate", 2 * kS, e);
    b.add("/divs/drift_estimate", 3 * kS, estimate(3, 1, 1.0));
    b.add("/divs/shift_vector", 3 * kS,
          {{"phase", "replay"},
           {"first_index", -1},
           {"distance_m", 1.0},
           {"values", {1.0, nullptr, 3.0}}});
    b.add("/daemon/mode", 4 * kS, {{"from", 7}, {"to", "idle"}, {"reason", nullptr}});
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  ASSERT_EQ(d.segments.size(), 1U);
  const Segment& r = d.segments[0];
  ASSERT_EQ(r.estimates.size(), 2U);
  EXPECT_TRUE(std::isnan(r.estimates[0].confidence));
  EXPECT_EQ(r.estimates[0].delta_y_m, 0.0);
  EXPECT_EQ(r.estimates[1].shift_columns, 3);
  ASSERT_EQ(r.shifts.size(), 1U);
  EXPECT_TRUE(std::isnan(r.shifts[0].values[1]));
  EXPECT_EQ(r.end_ns, 4 * kS);
  const std::string html = renderReportHtml(d);
  EXPECT_NE(html.find("id=\"fig-likelihood-1\""), std::string::npos);
  EXPECT_NE(html.find("replay distance (m)"), std::string::npos);
}

TEST_F(FlightLogDataTest, ADaemonSimLogShowsItsConfigAndItsScenarioAsParameterTables) {
  {
    LogBuilder b(path_);
    b.metadata("config", {{"divsd.toml", "[control]\nmode = \"paper\"  # the law\n"}});
    b.metadata("scenario", {{"scenario.toml", "name = \"corridor\"\n[replay]\noffset = 5.0\n"}});
    b.metadata("route", {{"event", "teach_saved"}, {"route", "A"}, {"frames", "10"}});
    b.metadata("route", {{"event", "replay_started"}, {"route", "A"}, {"frames", "10"}});
    b.mode(1 * kS, "idle", "replaying", "replay start");
    b.add("/divs/drift_estimate", 2 * kS, estimate(1, 0, 0.1));
    b.close();
  }
  FlightLogData d;
  ASSERT_FALSE(loadFlightLog(path_, d));
  EXPECT_EQ(d.route_metadata.size(), 2U) << "one per event, not merged into one";
  EXPECT_EQ(d.metadata.count("route"), 0U);
  const std::string html = renderReportHtml(d);
  EXPECT_NE(html.find("<h3>Parameters: divsd's effective configuration (divsd.toml)</h3>"),
            std::string::npos);
  EXPECT_NE(html.find("<h3>Parameters: the simulator's scenario (scenario.toml)</h3>"),
            std::string::npos);
  EXPECT_NE(html.find("id=\"parameters-config\">\n<tr><th>control.mode</th><td>&quot;paper&quot;"),
            std::string::npos);
  EXPECT_NE(html.find("id=\"parameters-scenario\">\n<tr><th>name</th>"), std::string::npos);
  EXPECT_NE(html.find("<th>replay.offset</th><td>5.0</td>"), std::string::npos);
  EXPECT_NE(html.find("event = replay_started, frames = 10, route = A"), std::string::npos);
}

}  // namespace
}  // namespace divsnav::review
