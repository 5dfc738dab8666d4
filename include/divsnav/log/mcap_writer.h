#pragma once

// The project's own MCAP writer, written from the MCAP format specification (major version 0,
// github.com/foxglove/mcap website/docs/spec): Debian 12 packages no MCAP library. It writes
// indexed, chunked files that Foxglove/Lichtblick and @mcap/core read:
//
//   magic, Header, Metadata*, (Chunk[Schema*, Channel*, Message*], MessageIndex*)*, DataEnd,
//   summary: Schema*, Channel*, Statistics, ChunkIndex*, MetadataIndex*,
//   SummaryOffset* (one per summary group), Footer, magic
//
// CRC-32 (zlib's) over every chunk's uncompressed records, over the data section (DataEnd) and
// over the summary (Footer). Chunks are zstd-compressed (libzstd) or stored as they are.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace divsnav::log {

/// \brief The compression of the chunks' records.
enum class McapCompression {
  kNone,  ///< stored as they are (compression "")
  kZstd,  ///< zstd (compression "zstd")
};

/// \brief A channel's or a Metadata record's string map (sorted by key, as written).
using McapStringMap = std::map<std::string, std::string>;

/// \brief How a McapWriter writes.
struct McapWriterOptions {
  McapCompression compression = McapCompression::kZstd;
  /// A chunk is closed (compressed, written, indexed) once its uncompressed records reach this
  /// many bytes; one message larger than it makes a chunk of its own. At least 1.
  std::size_t chunk_size_bytes = std::size_t{1} << 20;
  /// zstd's level (1 fastest … 19; 3 is zstd's default). Ignored for kNone.
  int zstd_level = 3;
  /// The Header's profile ("" : none of the well-known ones).
  std::string profile;
  /// fsync the file in close() before it reports success.
  bool fsync_on_close = false;
};

/// \brief Writes one MCAP file: schemas, channels, messages, metadata, then the index.
///
/// States: closed → open() → open (addSchema / addChannel / write / addMetadata, any order that
/// the format allows: a channel's schema first, a message's channel first) → close() → closed.
/// A failed write of the file (disk full, I/O error) puts the writer in a failed state: every
/// later call returns that same error, and close() closes the file unfinalized (readers refuse
/// it: no footer). Destroying an open writer calls close() and drops its error; call close()
/// yourself to learn it.
///
/// Buffered: records go to an in-memory chunk, chunks to a buffered file; the buffers are
/// reused, so after the first chunks a write() allocates only when a message is larger than any
/// before it. Not real-time safe (allocation, compression, disk I/O): use it on a recorder
/// thread. Not thread-safe: one thread at a time. Move-only.
class McapWriter {
 public:
  McapWriter();
  ~McapWriter();
  McapWriter(McapWriter&& other) noexcept;
  McapWriter& operator=(McapWriter&& other) noexcept;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// \brief Creates (or truncates) \a path and writes the magic and the Header (library
  /// "divsnav"). Closes an earlier open file first (dropping its error).
  /// \return an error sentence naming the path and the reason (bad options too); nullopt on
  /// success.
  [[nodiscard]] std::optional<std::string> open(const std::filesystem::path& path,
                                                const McapWriterOptions& options = {});

  /// \brief Declares a schema: \a name (e.g. "divsnav.msg.DriftEstimate"), its \a encoding
  /// ("jsonschema", "protobuf", … or "" for none) and its \a data (the schema text).
  /// \param[out] error when refused (not open, failed, 65535 schemas already): one sentence.
  /// \return the schema's id (1, 2, … in order), or nullopt with \a error.
  [[nodiscard]] std::optional<std::uint16_t> addSchema(std::string_view name,
                                                       std::string_view encoding,
                                                       std::span<const std::byte> data,
                                                       std::string* error = nullptr);
  /// \brief addSchema() with the schema as text.
  [[nodiscard]] std::optional<std::uint16_t> addSchema(std::string_view name,
                                                       std::string_view encoding,
                                                       std::string_view data,
                                                       std::string* error = nullptr);

  /// \brief Declares a channel: messages of \a message_encoding ("json", "protobuf", …) on
  /// \a topic with schema \a schema_id (0: no schema; otherwise one addSchema() returned).
  /// \param[out] error when refused (not open, failed, unknown schema, 65535 channels).
  /// \return the channel's id (1, 2, … in order), or nullopt with \a error.
  [[nodiscard]] std::optional<std::uint16_t> addChannel(std::uint16_t schema_id,
                                                        std::string_view topic,
                                                        std::string_view message_encoding,
                                                        const McapStringMap& metadata = {},
                                                        std::string* error = nullptr);

  /// \brief Writes one message on \a channel_id with the channel's next sequence number (0, 1,
  /// … per channel). Times in nanoseconds on the caller's time base (the daemon's: monotonic);
  /// messages need not come in log-time order.
  /// \return an error sentence (not open, unknown channel, the file's write failed); nullopt on
  /// success.
  [[nodiscard]] std::optional<std::string> write(std::uint16_t channel_id,
                                                 std::uint64_t log_time_ns,
                                                 std::uint64_t publish_time_ns,
                                                 std::span<const std::byte> data);
  /// \brief write() of \a size bytes at \a data.
  [[nodiscard]] std::optional<std::string> write(std::uint16_t channel_id,
                                                 std::uint64_t log_time_ns,
                                                 std::uint64_t publish_time_ns, const void* data,
                                                 std::size_t size);
  /// \brief write() with the caller's \a sequence number (mergeMcapFiles() keeps the inputs').
  [[nodiscard]] std::optional<std::string> writeWithSequence(std::uint16_t channel_id,
                                                             std::uint32_t sequence,
                                                             std::uint64_t log_time_ns,
                                                             std::uint64_t publish_time_ns,
                                                             std::span<const std::byte> data);

  /// \brief Writes a Metadata record \a name with \a metadata (e.g. the config, the build), and
  /// indexes it in the summary.
  /// \return an error sentence; nullopt on success.
  [[nodiscard]] std::optional<std::string> addMetadata(std::string_view name,
                                                       const McapStringMap& metadata);

  /// \brief Writes the open chunk, DataEnd, the summary, the summary offsets, the Footer and
  /// the closing magic, flushes (fsyncs with McapWriterOptions::fsync_on_close) and closes the
  /// file. After a failure it only closes the file, which stays unfinalized. The writer is
  /// closed afterwards whatever the outcome; closing a closed writer does nothing.
  /// \return the error that left the file unfinalized (this call's or an earlier one's);
  /// nullopt when the file is complete.
  [[nodiscard]] std::optional<std::string> close();

  /// \brief True between a successful open() and close().
  [[nodiscard]] bool isOpen() const;
  /// \brief The first error that failed the open file, if any.
  [[nodiscard]] const std::optional<std::string>& failure() const;
  /// \brief Messages written since open().
  [[nodiscard]] std::uint64_t messageCount() const;
  /// \brief Bytes handed to the file so far (what is on disk once flushed).
  [[nodiscard]] std::uint64_t bytesWritten() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace divsnav::log
