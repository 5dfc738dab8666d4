// FlightLogData: a flight log written here message by message (the JSON fields of
// src/log/flight_log_json.cpp) is split into teach and replay segments by /daemon/mode (a pause
// does not split a replay), odometry is made relative to each segment's start, faults become
// spans, loop timing gives percentiles, CAN frames are counted; a log that starts inside a
// replay (a dump with --since) still gets its replay.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "divsnav/log/mcap_writer.h"
#include "divsnav/review/flight_log_data.h"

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

class FlightLogDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = fs::temp_directory_path() /
            ("divs-review-data-" + std::to_string(getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".mcap");
  }
  void TearDown() override { fs::remove(path_); }
  fs::path path_;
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

}  // namespace
}  // namespace divsnav::review
