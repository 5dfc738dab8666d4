#pragma once

// A flight log (divsnav's MCAP file of JSON channels, src/log/flight_log_json.cpp) loaded into
// plain series for the review report: the teach and replay segments (split by /daemon/mode),
// each with its odometry, estimates, shift vectors, thumbnails, change images, commands and
// ground truth, its route (/daemon/route) and, for a replay, its teach; the modes, route events
// and faults against time; loop-timing samples; message counts per channel. High-rate channels
// that the report only counts (/can/frames, /control/wheel_setpoint, /divs/floor_vector, the
// replay's change vectors) are counted, not kept, and images are decimated, so an hour's log
// loads in bounded memory.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace divsnav::review {

/// \brief A planar pose: metres, radians counter-clockwise.
struct PlanarPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

struct OdometrySample {
  std::int64_t timestamp_ns = 0;
  double distance_m = 0.0;  ///< since the segment's first odometry
  PlanarPose pose;          ///< relative to the segment's first odometry pose
};

/// \brief One /divs/drift_estimate message (replay).
struct EstimateSample {
  std::int64_t timestamp_ns = 0;
  bool is_estimate = false;  ///< status "estimate"
  std::string use;
  int shift_columns = 0;
  int teach_index = -1;
  double confidence = 0.0;
  double delta_theta_deg = 0.0;
  double delta_y_m = 0.0;
  double distance_m = 0.0;  ///< since the replay start
};

/// \brief One /divs/shift_vector message.
struct ShiftSample {
  std::int64_t timestamp_ns = 0;
  int teach_index = -1;
  int first_index = 0;  ///< the shift s of values[0], columns
  double distance_m = 0.0;
  std::vector<float> values;
};

/// \brief One /camera/thumbnail message.
struct ThumbnailSample {
  std::int64_t timestamp_ns = 0;
  double distance_m = 0.0;
  std::int64_t sequence = 0;
  std::string jpeg_base64;
};

/// \brief One /divs/change_image message: a DiVS change image C (eq. 6), subsampled, mono8
/// (pixel = round(255 · C)); the pixels stay base64 until the report draws the image.
struct ChangeImageSample {
  std::int64_t timestamp_ns = 0;
  double distance_m = 0.0;  ///< since the teach or replay start
  std::int64_t selection_index = -1;
  /// Teach: the route's teach-vector index of the frame; replay: the teach vector it was
  /// compared with; −1: none.
  int teach_index = -1;
  std::int64_t sequence = 0;
  int width_px = 0;
  int height_px = 0;
  std::string pixels_base64;  ///< width_px × height_px bytes, row-major
};

/// \brief One /daemon/route message (or, in a log without that channel, a metadata record
/// named "route").
struct RouteEvent {
  std::int64_t timestamp_ns = 0;  ///< log time
  std::string event;              ///< teach_started, teach_saved, teach_failed, replay_started
  std::string route;
  std::int64_t frames = 0;  ///< teach_saved, replay_started
  double length_m = 0.0;    ///< teach_saved, replay_started
  bool complete = false;
};

struct CommandSample {
  std::int64_t timestamp_ns = 0;
  double distance_m = 0.0;  ///< segment odometry distance at the command (latest before it)
  double linear_mps = 0.0;
  double angular_radps = 0.0;
  std::string source;
};

/// \brief One /sim/ground_truth message, world frame.
struct GroundTruthSample {
  std::int64_t timestamp_ns = 0;
  PlanarPose pose;
  PlanarPose taught_pose;
  double lateral_error_m = 0.0;
  double heading_error_deg = 0.0;
};

/// Thumbnails kept per teach: the teach frames paired with replay frames are the nearest kept
/// ones (exact while a teach has fewer thumbnails than this).
inline constexpr std::size_t kMaxTeachThumbnails = 2048;
/// Thumbnails kept per replay: the strip shows 8 of them, evenly spaced.
inline constexpr std::size_t kMaxReplayThumbnails = 256;
/// Change images kept per teach and per replay, as the thumbnails (a stride that doubles).
inline constexpr std::size_t kMaxTeachChangeImages = 2048;
inline constexpr std::size_t kMaxReplayChangeImages = 256;

/// \brief One teach or one replay: from its /daemon/mode entry (or the first message of its
/// phase, for a log that starts inside it) to the next mode change out of it (or the log's end).
struct Segment {
  enum class Kind : std::uint8_t { kTeach, kReplay };
  Kind kind = Kind::kTeach;
  int number = 0;  ///< 1-based, per kind
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  bool started_in_log = false;  ///< a mode change into it is in the log
  std::string end_reason;       ///< the mode change that ended it ("" at the log's end)
  std::vector<OdometrySample> odometry;
  std::vector<EstimateSample> estimates;
  std::vector<ShiftSample> shifts;
  /// Every thumbnail_stride-th thumbnail of the segment (of thumbnails_seen): the stride doubles
  /// whenever more than kMaxTeachThumbnails / kMaxReplayThumbnails would be kept, so an hour's
  /// log stays in bounded memory (JPEGs are most of a log).
  std::vector<ThumbnailSample> thumbnails;
  std::uint64_t thumbnails_seen = 0;
  std::uint64_t thumbnail_stride = 1;
  /// Every change_image_stride-th change image (of change_images_seen), as the thumbnails.
  std::vector<ChangeImageSample> change_images;
  std::uint64_t change_images_seen = 0;
  std::uint64_t change_image_stride = 1;
  std::vector<CommandSample> commands;
  std::vector<GroundTruthSample> ground_truth;
  /// Teach: the timestamp_ns of each teach change vector, in order, and its teach_index (the
  /// route's teach-vector index; older logs wrote 0 for every teach vector: then the k-th
  /// vector is the route's vector k, known only when the teach started in the log).
  std::vector<std::int64_t> change_vector_ns;
  std::vector<int> change_vector_teach_index;
  /// The route (from /daemon/route): a teach's teach_started/teach_saved/teach_failed, a
  /// replay's replay_started; "" when the log has no route event for it.
  std::string route;
  std::vector<RouteEvent> route_events;  ///< the events of this segment, in time order
  /// Replay: index in FlightLogData::segments of its teach: the latest teach of the same route
  /// before it when route events name both; without route events the teach before it; −1 when
  /// its route's teach is not in the log.
  int teach_segment = -1;
};

/// \brief The timestamp_ns of \a teach's frame whose teach vector is \a teach_index (the
/// route's index), by the vectors' teach_index, or for an older log (every teach vector
/// logged with teach_index 0) as the teach_index-th vector of a teach that started in the log;
/// nullopt when unknown.
[[nodiscard]] std::optional<std::int64_t> teachVectorTimeNs(const Segment& teach, int teach_index);

struct ModeSpan {
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  std::string mode;
  std::string reason;  ///< of the change into it
};

struct FaultSpan {
  std::string kind;
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;  ///< the log's end when never cleared
  bool cleared = false;
  std::string message;
};

/// \brief Everything the report shows.
struct FlightLogData {
  std::filesystem::path path;
  std::string program;  ///< "divs-sim" or "divsd" (the metadata record's name), else ""
  std::map<std::string, std::map<std::string, std::string>> metadata;
  std::int64_t start_ns = 0;  ///< first message's log time
  std::int64_t end_ns = 0;
  std::uint64_t message_count = 0;
  std::map<std::string, std::uint64_t> message_counts;  ///< by topic
  std::vector<Segment> segments;                        ///< in time order
  std::vector<ModeSpan> modes;
  std::vector<FaultSpan> faults;
  std::vector<RouteEvent> route_events;  ///< every route event, in time order
  /// The metadata records named "route" (one per route event, its fields as strings).
  std::vector<std::map<std::string, std::string>> route_metadata;
  std::vector<float> capture_to_command_us;  ///< loop ticks with a new estimate (> 0)
  std::vector<float> wake_late_us;  ///< every tick's lateness after its deadline (≥ 0 ones)
  std::uint64_t loop_ticks = 0;
  std::uint64_t loop_overruns = 0;
  std::uint64_t undecodable_messages = 0;  ///< JSON that did not parse, skipped
};

/// \brief Called while reading: messages read so far, and the file's message count (0 when
/// it has no statistics).
using LoadProgress = std::function<void(std::uint64_t read, std::uint64_t total)>;

/// \brief Opens \a path (a finalized MCAP flight log) and checks it holds flight-log channels.
/// \return an error sentence (missing file, not MCAP, damaged, no flight-log channel); nullopt
/// when loadFlightLog() can read it. Not real-time safe (file I/O).
[[nodiscard]] std::optional<std::string> checkFlightLog(const std::filesystem::path& path);

/// \brief Reads every message of \a path into \a out (see the file's comment), in log-time
/// order, calling \a progress every 256 messages and once at the end. Not real-time safe
/// (file I/O, allocation); reentrant (no shared state).
/// \return an error sentence as checkFlightLog()'s, or the reader's for a damaged chunk.
[[nodiscard]] std::optional<std::string> loadFlightLog(const std::filesystem::path& path,
                                                       FlightLogData& out,
                                                       const LoadProgress& progress = {});

/// \brief The \a p-quantile (0..1, nearest rank) of \a values; 0 when empty.
[[nodiscard]] double percentile(std::vector<float> values, double p);

}  // namespace divsnav::review
