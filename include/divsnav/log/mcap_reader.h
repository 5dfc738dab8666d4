#pragma once

// The project's own MCAP reader, written from the MCAP format specification like McapWriter
// (Debian 12 packages no MCAP library). It reads finalized files — the ones McapWriter writes
// and any other conforming file whose messages are in chunks (zstd or uncompressed) or loose
// in the data section — and refuses truncated, unfinalized or damaged ones with one clear
// error. Attachments are skipped; lz4 chunks are refused.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "divsnav/log/mcap_writer.h"

namespace divsnav::log {

/// \brief A Schema record.
struct McapSchema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::vector<std::byte> data;
};

/// \brief A Channel record.
struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;
  McapStringMap metadata;
};

/// \brief The Statistics record.
struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

/// \brief A Metadata record.
struct McapMetadata {
  std::string name;
  McapStringMap metadata;
};

/// \brief One message as read: its channel (and the channel's schema, nullptr when none) and a
/// view of its bytes. The view and the pointers are valid until the next call to the iterator
/// that produced it (or the reader's destruction).
struct McapMessageView {
  const McapChannel* channel = nullptr;
  const McapSchema* schema = nullptr;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::span<const std::byte> data;
};

/// \brief The order messages are read in.
enum class McapReadOrder {
  kFile,     ///< as stored: chunk after chunk, record after record
  kLogTime,  ///< by log time; equal log times in file order (stable)
};

/// \brief How McapReader::open() checks a file.
struct McapReaderOptions {
  /// Check the DataEnd record's CRC of the whole data section at open() (reads it once). The
  /// summary's CRC is always checked, and each chunk's whenever it is decompressed.
  bool verify_data_section_crc = true;
};

class McapReader;

/// \brief Reads the messages of an open McapReader one at a time (pull). States: ready →
/// next() … → done (false: end, or error() set). Holds the chunks it is between (in log-time
/// order, those whose time ranges overlap). Not thread-safe; the reader must outlive it and not
/// be opened again while it is in use.
class McapMessageIterator {
 public:
  McapMessageIterator(McapMessageIterator&& other) noexcept;
  McapMessageIterator& operator=(McapMessageIterator&& other) noexcept;
  McapMessageIterator(const McapMessageIterator&) = delete;
  McapMessageIterator& operator=(const McapMessageIterator&) = delete;
  ~McapMessageIterator();

  /// \brief The next message into \a message.
  /// \return true with \a message filled; false at the end or on an error (a damaged chunk: a
  /// CRC mismatch, bad compression, a malformed record; a message on an unknown channel), then
  /// error() says which.
  [[nodiscard]] bool next(McapMessageView& message);
  /// \brief Why next() returned false, when it was not the end.
  [[nodiscard]] const std::optional<std::string>& error() const;

 private:
  friend class McapReader;
  struct State;
  explicit McapMessageIterator(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

/// \brief A finalized MCAP file, opened for reading.
///
/// States: closed → open() → open (summary accessors, messages()) → destroyed. open() checks
/// the magic at both ends, the Footer, the summary (its CRC, its records) and the data section's
/// structure record by record up to DataEnd (and its CRC, by default); it reads no message.
/// Not real-time safe (file I/O, allocation). Not thread-safe. Move-only.
class McapReader {
 public:
  McapReader();
  ~McapReader();
  McapReader(McapReader&& other) noexcept;
  McapReader& operator=(McapReader&& other) noexcept;
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  /// \brief Opens and checks \a path (see the class).
  /// \return an error sentence naming the path and what is wrong (e.g. "truncated or not
  /// finalized"); nullopt on success.
  [[nodiscard]] std::optional<std::string> open(const std::filesystem::path& path,
                                                const McapReaderOptions& options = {});

  /// \brief The Header's profile and library.
  [[nodiscard]] const std::string& profile() const;
  [[nodiscard]] const std::string& library() const;
  /// \brief The schemas and channels by id: the summary's, else those of the data section
  /// outside chunks (a file without summary may declare more inside its chunks).
  [[nodiscard]] const std::map<std::uint16_t, McapSchema>& schemas() const;
  [[nodiscard]] const std::map<std::uint16_t, McapChannel>& channels() const;
  /// \brief The Statistics record, when the file has one.
  [[nodiscard]] const std::optional<McapStatistics>& statistics() const;
  /// \brief Every Metadata record, in file order.
  [[nodiscard]] const std::vector<McapMetadata>& metadata() const;
  /// \brief How many chunks the data section holds.
  [[nodiscard]] std::size_t chunkCount() const;
  [[nodiscard]] const std::filesystem::path& path() const;

  /// \brief An iterator over every message in \a order. Requires a successful open().
  [[nodiscard]] McapMessageIterator messages(McapReadOrder order = McapReadOrder::kLogTime) const;

  /// \brief Calls \a visit for every message in \a order until it returns false.
  /// \return the iterator's error; nullopt when every message was read (or visit stopped).
  [[nodiscard]] std::optional<std::string> forEachMessage(
      McapReadOrder order, const std::function<bool(const McapMessageView&)>& visit) const;

 private:
  friend class McapMessageIterator;
  struct State;
  std::unique_ptr<State> state_;
};

/// \brief Merges the finalized MCAP files \a inputs into one indexed file \a output: every
/// message with a log time at or after \a since_ns, in log-time order (equal times: input order,
/// then file order), each with its sequence number and times. Channels with the same topic,
/// message encoding and schema (name, encoding, data) become one channel; the first input's
/// channel metadata is kept. Every Metadata record is copied once (identical ones, as the
/// segments of one log repeat them, only once). \a output is written to a
/// temporary file beside it and renamed into place only when complete (fsynced): a failure
/// leaves no partial \a output. Not real-time safe.
/// \return an error sentence (naming the input or output at fault); nullopt on success.
[[nodiscard]] std::optional<std::string> mergeMcapFiles(
    std::span<const std::filesystem::path> inputs, const std::filesystem::path& output,
    std::uint64_t since_ns = 0, const McapWriterOptions& options = {});

}  // namespace divsnav::log
