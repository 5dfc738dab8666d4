#pragma once
// The flight recorder's disk side: flight records (flight_record.h) as MCAP messages, one
// channel per record type, JSON-encoded with a JSON-schema schema each (what Foxglove and
// Lichtblick read); thumbnails as foxglove.CompressedImage (JPEG), faults as foxglove.Log.
// Not real-time safe (allocation, compression, disk I/O): a recorder thread's, or a tool's.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "divsnav/log/flight_record.h"
#include "divsnav/log/mcap_writer.h"

namespace divsnav::log {

/// \brief The MCAP channel of a record type.
struct ChannelDescription {
  std::string_view topic;        ///< e.g. "/divs/drift_estimate"
  std::string_view schema_name;  ///< e.g. "divsnav.msg.DriftEstimate", "foxglove.Log"
  std::string_view schema_json;  ///< its JSON schema (encoding "jsonschema")
};

/// \brief The channel \a type is written on; nullptr for a type this build does not know.
[[nodiscard]] const ChannelDescription* channelOf(RecordType type);

/// \brief Every record type this build writes, in RecordType order.
[[nodiscard]] std::span<const RecordType> allRecordTypes();

/// \brief Named Metadata records (config, version, route …) written at the start of a file.
using FlightLogMetadata = std::vector<std::pair<std::string, McapStringMap>>;

/// \brief Writes flight records into one MCAP file. Channels (and their schemas) are added on
/// the first record of their type. Move-only; one thread at a time.
class FlightLogFile {
 public:
  FlightLogFile();
  ~FlightLogFile();
  FlightLogFile(FlightLogFile&& other) noexcept;
  FlightLogFile& operator=(FlightLogFile&& other) noexcept;
  FlightLogFile(const FlightLogFile&) = delete;
  FlightLogFile& operator=(const FlightLogFile&) = delete;

  /// \brief Creates \a path and writes \a metadata. \return an error sentence, or nullopt.
  [[nodiscard]] std::optional<std::string> open(const std::filesystem::path& path,
                                                const FlightLogMetadata& metadata,
                                                const McapWriterOptions& options = {});
  /// \brief Writes one record as it came out of a FlightRecordQueue (header and payload).
  /// A record that does not decode (unknown type, wrong size) is skipped and counted, not an
  /// error. \return an error sentence when the file's write failed (the file is then unusable).
  [[nodiscard]] std::optional<std::string> write(std::span<const std::byte> record);
  /// \brief Writes a metadata record (outside the chunks, where it comes in the file).
  /// \return an error sentence when the write failed (the file is then unusable).
  [[nodiscard]] std::optional<std::string> addMetadata(std::string_view name,
                                                       const McapStringMap& metadata);
  /// \brief Finalizes the file (summary, footer). \return the error that left it unfinalized.
  [[nodiscard]] std::optional<std::string> close();

  [[nodiscard]] bool isOpen() const;
  [[nodiscard]] std::uint64_t messageCount() const;
  [[nodiscard]] std::uint64_t bytesWritten() const;
  /// \brief Records skipped because they did not decode, since open().
  [[nodiscard]] std::uint64_t malformedRecords() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// \brief The bytes of a record of \a message, as a FlightRecordQueue queues them (for callers
/// that write records directly, such as the simulator and the tests). Allocates.
template <typename T>
[[nodiscard]] std::vector<std::byte> makeRecord(const T& message) {
  RecordHeader header;
  header.type = RecordTypeOf<T>::value;
  header.payload_bytes = sizeof(T);
  header.timestamp_ns = message.timestamp_ns;
  std::vector<std::byte> out(sizeof(RecordHeader) + sizeof(T));
  std::memcpy(out.data(), &header, sizeof(RecordHeader));
  std::memcpy(out.data() + sizeof(RecordHeader), &message, sizeof(T));
  return out;
}

/// \brief The wall clock now (UTC) as it appears in flight-log file names, e.g.
/// "20261221T201500Z" (segments, dumps).
[[nodiscard]] std::string utcFileStamp();

/// \brief How a SegmentedFlightLog keeps its segments.
struct SegmentedFlightLogOptions {
  std::filesystem::path directory;                    ///< LOGS_DIR: finalized segments are *.mcap
  std::int64_t segment_duration_ns = 60'000'000'000;  ///< a segment is closed after this long
  std::uint64_t segment_max_bytes = 64ull << 20;      ///< … or once it holds this many bytes
  std::int64_t keep_ns = 30LL * 60 * 1'000'000'000;   ///< finalized segments older go
  std::uint64_t quota_bytes = 2ull << 30;  ///< all segments together; the oldest go first
  /// After a failed write (full disk), how long before a new segment is tried.
  std::int64_t retry_ns = 5'000'000'000;
  McapWriterOptions writer;
};

/// \brief What a SegmentedFlightLog is doing, for `status --json`.
struct FlightLogStatus {
  bool writing = false;            ///< a segment is open and healthy
  std::string error;               ///< the last failure ("" : none since the last success)
  std::uint64_t segments = 0;      ///< finalized segments on disk
  std::uint64_t bytes = 0;         ///< their bytes plus the open segment's
  std::uint64_t messages = 0;      ///< messages written since open()
  std::uint64_t lost_records = 0;  ///< records lost to a failed segment since open()
};

/// \brief The daemon's flight recorder on disk: a ring of bounded, finalized MCAP segments in
/// one directory. The open segment is `*.mcap.open` (a viewer refuses a file without footer,
/// so a crash loses only it); it is renamed to `*.mcap` once finalized. Finalized segments
/// older than keep_ns go, except those of the current teach or replay (since markRunStart());
/// whatever the age, the oldest go while all segments exceed quota_bytes. A failed write (full
/// disk, I/O error) drops the open segment, is reported in status(), and a new segment is tried
/// retry_ns later: the log never stops the caller. One thread.
class SegmentedFlightLog {
 public:
  SegmentedFlightLog();
  ~SegmentedFlightLog();
  SegmentedFlightLog(const SegmentedFlightLog&) = delete;
  SegmentedFlightLog& operator=(const SegmentedFlightLog&) = delete;
  SegmentedFlightLog(SegmentedFlightLog&&) = delete;
  SegmentedFlightLog& operator=(SegmentedFlightLog&&) = delete;

  /// \brief Creates the directory if need be, takes over the segments a crash left open
  /// (finalized ones are renamed *.mcap, the others, unreadable, removed), and starts.
  /// \param[in] metadata written at the start of every segment.
  /// \return an error sentence when the directory is unusable (nothing is written then).
  [[nodiscard]] std::optional<std::string> open(const SegmentedFlightLogOptions& options,
                                                FlightLogMetadata metadata, std::int64_t now_ns);
  /// \brief Writes a record; rotates, retries and applies the quota as due. \a now_ns is the
  /// caller's monotonic clock.
  void write(std::span<const std::byte> record, std::int64_t now_ns);
  /// \brief Sets the metadata record \a name (replacing the one of that name): written into
  /// the open segment now and at the start of every later one (e.g. the route being taught
  /// or replayed). A failed write drops the open segment, as write() does.
  void setMetadata(const std::string& name, const McapStringMap& metadata, std::int64_t now_ns);
  /// \brief Rotates and prunes when due even when no record comes.
  void tick(std::int64_t now_ns);
  /// \brief Finalizes the open segment now (the next record opens a new one), e.g. before a
  /// dump. \return the finalized segments, oldest first.
  std::vector<std::filesystem::path> finalize(std::int64_t now_ns);
  /// \brief Protects the segments from now on against the age limit (a teach or replay began).
  void markRunStart();
  /// \brief Lifts the protection (the run ended); its segments age as any other.
  void markRunEnd();
  /// \brief Finalizes and stops.
  void close();

  [[nodiscard]] FlightLogStatus status() const;
  /// \brief Finalized segments on disk, oldest first.
  [[nodiscard]] std::vector<std::filesystem::path> segments() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace divsnav::log
