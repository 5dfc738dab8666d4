#pragma once
// The flight recorder's records: what a real-time thread queues for the recorder thread, one
// record per message (the msg:: structs, declared once in divsnav/msg/messages.h) or per
// vector or thumbnail whose size is only known at configure time. The recorder thread turns
// each record into one MCAP message on the channel of its type (flight_log.h).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <type_traits>

#include "divsnav/core/divs_stream.h"
#include "divsnav/core/image_view.h"
#include "divsnav/msg/messages.h"
#include "divsnav/pipeline/spsc_byte_ring.h"

namespace divsnav::log {

/// \brief What a record holds; one MCAP channel each.
enum class RecordType : std::uint16_t {
  kOdometry = 1,     ///< msg::Odometry
  kDriftEstimate,    ///< msg::DriftEstimate
  kVelocityCommand,  ///< msg::VelocityCommand
  kWheelSetpoint,    ///< msg::WheelSetpoint
  kModeChange,       ///< msg::ModeChange
  kFault,            ///< msg::Fault
  kLoopTiming,       ///< msg::LoopTiming
  kCanFrame,         ///< msg::CanFrameRecord
  kChangeVector,     ///< VectorRecord + float[count]: a change vector (teach or replay)
  kShiftVector,      ///< VectorRecord + double[count]: a shift vector S(−m) … S(m)
  kFloorVector,      ///< VectorRecord + float[count]: a floor (ground) profile
  kFrameThumbnail,   ///< ImageRecord + mono8 pixels: a selected camera frame, downsampled
  kGroundTruth,      ///< msg::GroundTruth (the simulator's)
  kChangeImage,      ///< ChangeImageRecord + uint8 counts: a DiVS change image, sampled
  kRouteEvent,       ///< msg::RouteEvent
};

/// \brief Every record starts with this.
struct RecordHeader {
  RecordType type = RecordType::kOdometry;
  std::uint16_t reserved = 0;
  std::uint32_t payload_bytes = 0;  ///< bytes after the header
  std::int64_t timestamp_ns = 0;    ///< the message's time (its log time in the MCAP file)
};

/// \brief Whose a vector or thumbnail is.
enum class RecordPhase : std::uint8_t { kTeach, kReplay };

/// \brief The payload head of kChangeVector, kShiftVector and kFloorVector records.
struct VectorRecord {
  static constexpr std::string_view kChangeTopic = "/divs/change_vector";
  static constexpr std::string_view kShiftTopic = "/divs/shift_vector";
  static constexpr std::string_view kFloorTopic = "/divs/floor_vector";
  std::uint64_t selection_index = 0;  ///< selected frames before this one since the start
  std::uint64_t teach_index = 0;      ///< shift vectors: the teach vector compared with
  std::int32_t first_index = 0;       ///< index of the first value (shift vectors: −m)
  std::uint32_t count = 0;            ///< values that follow
  double distance_m = 0.0;            ///< odometry distance since the teach or replay start
  RecordPhase phase = RecordPhase::kReplay;
};

/// \brief The payload head of a kFrameThumbnail record; width × height mono8 pixels follow.
struct ImageRecord {
  static constexpr std::string_view kTopic = "/camera/thumbnail";
  std::uint64_t sequence = 0;  ///< the frame's driver sequence number
  std::uint16_t width_px = 0;
  std::uint16_t height_px = 0;
  RecordPhase phase = RecordPhase::kReplay;
  double distance_m = 0.0;  ///< odometry distance since the teach or replay start
};

/// \brief The payload head of a kChangeImage record; width × height counts follow, each
/// Σ B over the last window_frames binary images at one sampled pixel (the change image
/// C = count / window_frames, eq. 6; core::DivsStream::sampledChangeCounts()).
struct ChangeImageRecord {
  static constexpr std::string_view kTopic = "/divs/change_image";
  std::uint64_t selection_index = 0;  ///< selected frames before this one since the start
  std::int64_t teach_index = -1;      ///< teach: its route vector; replay: the one compared
  std::uint64_t sequence = 0;         ///< the frame's driver sequence number
  std::uint16_t width_px = 0;
  std::uint16_t height_px = 0;
  std::uint16_t window_frames = 0;  ///< w
  RecordPhase phase = RecordPhase::kReplay;
  double distance_m = 0.0;  ///< odometry distance since the teach or replay start
};

/// \brief A stream's change image, sampled (core::DivsStream::sampledChangeCounts()):
/// borrowed for one push.
struct ChangeImageView {
  std::span<const std::uint8_t> counts;  ///< width_px × height_px, row-major; empty: none
  int width_px = 0;
  int height_px = 0;
  int window_frames = 0;  ///< w
};

/// \brief Which frame records pushTeachFrame() and pushReplayFrame() queue.
struct FrameLogging {
  int thumbnail_step = 4;      ///< thumbnails keep every n-th pixel of every n-th row (≥ 1)
  int change_image_every = 5;  ///< a change image with every n-th selected frame (0: none)
};

/// \brief \a stream's sampled change image (empty unless DivsStream::sampleChangeImage()).
[[nodiscard]] inline ChangeImageView changeImageOf(const core::DivsStream& stream) noexcept {
  return {stream.sampledChangeCounts(), stream.sampledWidth(), stream.sampledHeight(),
          stream.windowFrames()};
}

template <typename T>
struct RecordTypeOf;
template <>
struct RecordTypeOf<msg::Odometry> : std::integral_constant<RecordType, RecordType::kOdometry> {};
template <>
struct RecordTypeOf<msg::DriftEstimate>
    : std::integral_constant<RecordType, RecordType::kDriftEstimate> {};
template <>
struct RecordTypeOf<msg::VelocityCommand>
    : std::integral_constant<RecordType, RecordType::kVelocityCommand> {};
template <>
struct RecordTypeOf<msg::WheelSetpoint>
    : std::integral_constant<RecordType, RecordType::kWheelSetpoint> {};
template <>
struct RecordTypeOf<msg::ModeChange> : std::integral_constant<RecordType, RecordType::kModeChange> {
};
template <>
struct RecordTypeOf<msg::Fault> : std::integral_constant<RecordType, RecordType::kFault> {};
template <>
struct RecordTypeOf<msg::LoopTiming> : std::integral_constant<RecordType, RecordType::kLoopTiming> {
};
template <>
struct RecordTypeOf<msg::CanFrameRecord>
    : std::integral_constant<RecordType, RecordType::kCanFrame> {};
template <>
struct RecordTypeOf<msg::GroundTruth>
    : std::integral_constant<RecordType, RecordType::kGroundTruth> {};
template <>
struct RecordTypeOf<msg::RouteEvent> : std::integral_constant<RecordType, RecordType::kRouteEvent> {
};

/// \brief The real-time side of the flight recorder: one per producer thread (it wraps an SPSC
/// ring). Every push is wait-free and allocation-free; a push that finds the ring full drops
/// the record and counts it (the recorder fell behind: the robot never waits for its log).
class FlightRecordQueue {
 public:
  /// \param[in] capacity_bytes the ring's size (allocated here, before the real-time path).
  explicit FlightRecordQueue(std::size_t capacity_bytes) : ring_(capacity_bytes) {}

  /// \brief Queues a message. Producer thread.
  template <typename T>
  bool push(const T& message) noexcept {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::span<std::byte> out =
        reserve(RecordTypeOf<T>::value, message.timestamp_ns, sizeof(T));
    if (out.empty()) {
      return false;
    }
    T shifted = message;
    shifted.timestamp_ns += time_offset_ns_;
    std::memcpy(out.data(), &shifted, sizeof(T));
    ring_.commit();
    return true;
  }

  /// \brief Added to the time of every record pushed from now on (the simulator's replay,
  /// whose clock starts at zero again, follows its teach in one log). Producer thread.
  void setTimeOffset(std::int64_t offset_ns) noexcept { time_offset_ns_ = offset_ns; }

  /// \brief Queues a vector record (kChangeVector, kFloorVector: float; kShiftVector: double).
  template <typename Value>
  bool pushVector(RecordType type, std::int64_t timestamp_ns, VectorRecord head,
                  std::span<const Value> values) noexcept {
    head.count = static_cast<std::uint32_t>(values.size());
    const std::size_t bytes = values.size() * sizeof(Value);
    const std::span<std::byte> out = reserve(type, timestamp_ns, sizeof(VectorRecord) + bytes);
    if (out.empty()) {
      return false;
    }
    std::memcpy(out.data(), &head, sizeof(VectorRecord));
    if (bytes != 0) {
      std::memcpy(out.data() + sizeof(VectorRecord), values.data(), bytes);
    }
    ring_.commit();
    return true;
  }

  /// \brief Queues a thumbnail of \a frame: every \a step-th column of every \a step-th row
  /// (step ≥ 1), as mono8. Producer thread.
  bool pushThumbnail(std::int64_t timestamp_ns, ImageRecord head, const core::ImageView& frame,
                     int step) noexcept;

  /// \brief Which frame records the two calls below queue. Before the real-time path.
  void setFrameLogging(const FrameLogging& logging) noexcept { frame_logging_ = logging; }
  [[nodiscard]] const FrameLogging& frameLogging() const noexcept { return frame_logging_; }

  /// \brief The records of one selected teach frame (divsd's estimation thread and divs-sim
  /// queue the same): its thumbnail and, when it has one, its change vector and (every
  /// change_image_every-th frame) its change image. Producer thread.
  /// \param[in] teach_index the frame's vector in the route; −1: it has none (the stream is
  ///            filling, a turn), change_vector is then empty.
  void pushTeachFrame(std::int64_t timestamp_ns, std::uint64_t sequence,
                      std::uint64_t selection_index, std::int64_t teach_index, double distance_m,
                      const core::ImageView& image, std::span<const float> change_vector,
                      const ChangeImageView& change_image) noexcept;
  /// \brief The records of one replay frame: the estimation stage's message; for a selected
  /// frame its thumbnail; for an estimate its change, shift (S(−m) … S(m)) and floor vectors
  /// and (every change_image_every-th selected frame) its change image. Nothing while no
  /// replay runs. Producer thread.
  /// \param[in] floor_vector empty: no floor comparison came with the estimate.
  void pushReplayFrame(const msg::DriftEstimate& estimate, std::uint64_t sequence,
                       const core::ImageView& image, std::span<const float> change_vector,
                       std::span<const double> shift_vector, std::span<const float> floor_vector,
                       const ChangeImageView& change_image) noexcept;
  /// \brief Queues a change image record. Producer thread.
  bool pushChangeImage(std::int64_t timestamp_ns, ChangeImageRecord head,
                       const ChangeImageView& image) noexcept;

  /// \brief Records dropped because the ring was full, since construction. Any thread.
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }

  /// \brief The consumer's side: the oldest record (header included) in place. Recorder
  /// thread only; valid until pop().
  [[nodiscard]] bool peek(std::span<const std::byte>& record) noexcept {
    return ring_.peek(record);
  }
  void pop() noexcept { ring_.pop(); }

 private:
  std::span<std::byte> reserve(RecordType type, std::int64_t timestamp_ns,
                               std::size_t payload_bytes) noexcept;

  pipeline::SpscByteRing ring_;
  std::atomic<std::uint64_t> dropped_{0};
  std::int64_t time_offset_ns_ = 0;
  FrameLogging frame_logging_;
};

}  // namespace divsnav::log
