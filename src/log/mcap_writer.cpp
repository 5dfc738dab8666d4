#include "divsnav/log/mcap_writer.h"

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <limits>
#include <utility>

#include "mcap_format.h"

namespace divsnav::log {
namespace {

/// The file buffer is handed to write(2) once it holds this much.
constexpr std::size_t kFileBufferBytes = std::size_t{256} << 10;
constexpr std::string_view kLibrary = "divsnav";
constexpr std::uint16_t kMaxId = std::numeric_limits<std::uint16_t>::max();

struct ChunkIndexEntry {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct MetadataIndexEntry {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

void encodeStringMap(mcap::Encoder& e, const McapStringMap& map) {
  const std::size_t start = e.beginPrefixed32();
  for (const auto& [key, value] : map) {
    e.string(key);
    e.string(value);
  }
  e.endPrefixed32(start);
}

/// An add…() call refused: the reason into \a error (when given), no id.
std::optional<std::uint16_t> refuseId(const std::string& problem, std::string* error) {
  if (error != nullptr) {
    *error = problem;
  }
  return std::nullopt;
}

}  // namespace

struct McapWriter::State {
  State() = default;
  ~State() {
    if (zstd != nullptr) {
      ZSTD_freeCCtx(zstd);
    }
    if (fd >= 0) {
      ::close(fd);
    }
  }
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  State(State&&) = delete;
  State& operator=(State&&) = delete;

  McapWriterOptions options;
  std::filesystem::path path;
  int fd = -1;
  std::optional<std::string> failure;

  // The file: bytes not yet handed to write(2), the offset of the next byte emitted and the
  // running CRC of the current CRC region (the data section, then the summary).
  std::vector<std::uint8_t> out;
  std::uint64_t offset = 0;
  std::uint32_t crc = 0;

  // The open chunk: its uncompressed records and, per channel id, its messages' (log time,
  // offset in the records); the channels with messages in it, in order of first message.
  std::vector<std::uint8_t> chunk;
  std::vector<std::uint8_t> compressed;
  std::vector<std::uint8_t> scratch;
  std::uint64_t chunk_start_ns = 0;
  std::uint64_t chunk_end_ns = 0;
  bool chunk_has_messages = false;
  std::vector<std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_message_index;
  std::vector<std::uint16_t> chunk_channels;
  ZSTD_CCtx* zstd = nullptr;

  // The summary: Schema and Channel records as written, per-channel counters (index = id).
  std::vector<std::uint8_t> schema_records;
  std::vector<std::uint8_t> channel_records;
  std::uint16_t schema_count = 0;
  std::uint16_t channel_count = 0;
  std::vector<std::uint32_t> channel_sequence{0};
  std::vector<std::uint64_t> channel_messages{0};
  std::vector<ChunkIndexEntry> chunk_indexes;
  std::vector<MetadataIndexEntry> metadata_indexes;
  std::uint64_t message_count = 0;
  std::uint64_t message_start_ns = 0;
  std::uint64_t message_end_ns = 0;

  std::optional<std::string> fail(std::string error) {
    if (!failure) {
      failure = std::move(error);
    }
    return failure;
  }

  [[nodiscard]] std::optional<std::string> usable() const {
    if (failure) {
      return failure;
    }
    if (fd < 0) {
      return std::string("the MCAP writer is not open");
    }
    return std::nullopt;
  }

  /// Hands the buffered bytes to the file.
  std::optional<std::string> flushOut() {
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = ::write(fd, out.data() + done, out.size() - done);
      if (n < 0) {
        if (errno == EINTR) {
          continue;
        }
        const int e = errno;
        out.clear();
        return fail("cannot write " + path.string() + ": " + mcap::systemReason(e));
      }
      done += static_cast<std::size_t>(n);
    }
    out.clear();
    return std::nullopt;
  }

  /// Appends \a size bytes to the file (through the buffer), into the running CRC.
  std::optional<std::string> emit(const std::uint8_t* data, std::size_t size) {
    if (failure) {
      return failure;
    }
    crc = mcap::crc32(crc, data, size);
    offset += size;
    if (out.size() + size > kFileBufferBytes && !out.empty()) {
      if (auto error = flushOut()) {
        return error;
      }
    }
    if (size >= kFileBufferBytes) {
      // Large pieces (compressed chunks) go straight to the file, not through the buffer.
      std::size_t done = 0;
      while (done < size) {
        const ssize_t n = ::write(fd, data + done, size - done);
        if (n < 0) {
          if (errno == EINTR) {
            continue;
          }
          return fail("cannot write " + path.string() + ": " + mcap::systemReason(errno));
        }
        done += static_cast<std::size_t>(n);
      }
      return std::nullopt;
    }
    out.insert(out.end(), data, data + size);
    return std::nullopt;
  }
  std::optional<std::string> emit(const std::vector<std::uint8_t>& bytes) {
    return emit(bytes.data(), bytes.size());
  }

  /// Compresses and writes the open chunk and its message indexes; no-op when it is empty.
  std::optional<std::string> closeChunk() {
    if (failure) {
      return failure;
    }
    if (chunk.empty()) {
      return std::nullopt;
    }
    const std::uint32_t records_crc = mcap::crc32(0, chunk.data(), chunk.size());
    std::string_view compression;
    const std::uint8_t* records = chunk.data();
    std::size_t records_size = chunk.size();
    if (options.compression == McapCompression::kZstd) {
      compression = "zstd";
      compressed.resize(ZSTD_compressBound(chunk.size()));
      const std::size_t n = ZSTD_compressCCtx(zstd, compressed.data(), compressed.size(),
                                              chunk.data(), chunk.size(), options.zstd_level);
      if (ZSTD_isError(n) != 0U) {
        return fail("cannot write " + path.string() +
                    ": zstd compression failed: " + ZSTD_getErrorName(n));
      }
      records = compressed.data();
      records_size = n;
    }

    ChunkIndexEntry index;
    index.message_start_time = chunk_has_messages ? chunk_start_ns : 0;
    index.message_end_time = chunk_has_messages ? chunk_end_ns : 0;
    index.chunk_start_offset = offset;
    index.compressed_size = records_size;
    index.uncompressed_size = chunk.size();

    scratch.clear();
    mcap::Encoder e(scratch);
    e.u8(mcap::kChunk);
    e.u64(8 + 8 + 8 + 4 + 4 + compression.size() + 8 + records_size);
    e.u64(index.message_start_time);
    e.u64(index.message_end_time);
    e.u64(chunk.size());
    e.u32(records_crc);
    e.string(compression);
    e.u64(records_size);
    if (auto error = emit(scratch)) {
      return error;
    }
    if (auto error = emit(records, records_size)) {
      return error;
    }
    index.chunk_length = offset - index.chunk_start_offset;

    // One MessageIndex per channel with messages in the chunk, in channel id order.
    std::sort(chunk_channels.begin(), chunk_channels.end());
    const std::uint64_t message_index_start = offset;
    for (const std::uint16_t channel : chunk_channels) {
      auto& entries = chunk_message_index[channel];
      index.message_index_offsets.emplace_back(channel, offset);
      scratch.clear();
      const std::size_t content = e.beginRecord(mcap::kMessageIndex);
      e.u16(channel);
      e.u32(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [log_time, record_offset] : entries) {
        e.u64(log_time);
        e.u64(record_offset);
      }
      e.endRecord(content);
      entries.clear();
      if (auto error = emit(scratch)) {
        return error;
      }
    }
    index.message_index_length = offset - message_index_start;
    chunk_indexes.push_back(std::move(index));

    chunk.clear();
    chunk_channels.clear();
    chunk_has_messages = false;
    return std::nullopt;
  }

  /// Writes everything after the data section's last record, then the closing magic.
  std::optional<std::string> finish() {
    if (auto error = closeChunk()) {
      return error;
    }
    scratch.clear();
    mcap::Encoder e(scratch);
    e.u8(mcap::kDataEnd);
    e.u64(4);
    e.u32(crc);  // every byte of the file before this record
    if (auto error = emit(scratch)) {
      return error;
    }

    // The summary, grouped by opcode; the Channels before the Statistics that count them.
    crc = 0;
    const std::uint64_t summary_start = offset;
    struct Group {
      std::uint8_t opcode;
      std::uint64_t start;
      std::uint64_t length;
    };
    std::vector<Group> groups;
    auto group = [&](std::uint8_t opcode, const std::vector<std::uint8_t>& bytes) {
      if (bytes.empty()) {
        return emit(bytes);
      }
      groups.push_back({opcode, offset, bytes.size()});
      return emit(bytes);
    };
    if (auto error = group(mcap::kSchema, schema_records)) {
      return error;
    }
    if (auto error = group(mcap::kChannel, channel_records)) {
      return error;
    }

    scratch.clear();
    std::size_t content = e.beginRecord(mcap::kStatistics);
    e.u64(message_count);
    e.u16(schema_count);
    e.u32(channel_count);
    e.u32(0);  // attachments
    e.u32(static_cast<std::uint32_t>(metadata_indexes.size()));
    e.u32(static_cast<std::uint32_t>(chunk_indexes.size()));
    e.u64(message_count > 0 ? message_start_ns : 0);
    e.u64(message_count > 0 ? message_end_ns : 0);
    const std::size_t counts = e.beginPrefixed32();
    for (std::uint16_t id = 1; id <= channel_count; ++id) {
      e.u16(id);
      e.u64(channel_messages[id]);
    }
    e.endPrefixed32(counts);
    e.endRecord(content);
    if (auto error = group(mcap::kStatistics, scratch)) {
      return error;
    }

    scratch.clear();
    for (const ChunkIndexEntry& c : chunk_indexes) {
      content = e.beginRecord(mcap::kChunkIndex);
      e.u64(c.message_start_time);
      e.u64(c.message_end_time);
      e.u64(c.chunk_start_offset);
      e.u64(c.chunk_length);
      const std::size_t offsets = e.beginPrefixed32();
      for (const auto& [channel, at] : c.message_index_offsets) {
        e.u16(channel);
        e.u64(at);
      }
      e.endPrefixed32(offsets);
      e.u64(c.message_index_length);
      e.string(options.compression == McapCompression::kZstd ? "zstd" : "");
      e.u64(c.compressed_size);
      e.u64(c.uncompressed_size);
      e.endRecord(content);
    }
    if (auto error = group(mcap::kChunkIndex, scratch)) {
      return error;
    }

    scratch.clear();
    for (const MetadataIndexEntry& m : metadata_indexes) {
      content = e.beginRecord(mcap::kMetadataIndex);
      e.u64(m.offset);
      e.u64(m.length);
      e.string(m.name);
      e.endRecord(content);
    }
    if (auto error = group(mcap::kMetadataIndex, scratch)) {
      return error;
    }

    const std::uint64_t summary_offset_start = offset;
    scratch.clear();
    for (const Group& g : groups) {
      content = e.beginRecord(mcap::kSummaryOffset);
      e.u8(g.opcode);
      e.u64(g.start);
      e.u64(g.length);
      e.endRecord(content);
    }
    if (auto error = emit(scratch)) {
      return error;
    }

    scratch.clear();
    e.u8(mcap::kFooter);
    e.u64(mcap::kFooterContentBytes);
    e.u64(summary_start);
    e.u64(summary_offset_start);
    if (auto error = emit(scratch)) {
      return error;
    }
    scratch.clear();
    e.u32(crc);  // the summary through summary_offset_start
    e.bytes(mcap::kMagic.data(), mcap::kMagic.size());
    if (auto error = emit(scratch)) {
      return error;
    }
    return flushOut();
  }
};

McapWriter::McapWriter() = default;

McapWriter::~McapWriter() {
  if (isOpen()) {
    (void)close();
  }
}

McapWriter::McapWriter(McapWriter&& other) noexcept : state_(std::move(other.state_)) {}

McapWriter& McapWriter::operator=(McapWriter&& other) noexcept {
  if (this != &other) {
    if (isOpen()) {
      (void)close();
    }
    state_ = std::move(other.state_);
  }
  return *this;
}

std::optional<std::string> McapWriter::open(const std::filesystem::path& path,
                                            const McapWriterOptions& options) {
  if (isOpen()) {
    (void)close();
  }
  state_.reset();
  if (options.chunk_size_bytes == 0) {
    return "cannot write " + path.string() + ": the chunk size must be at least 1 byte";
  }
  if (options.compression == McapCompression::kZstd &&
      (options.zstd_level < 1 || options.zstd_level > ZSTD_maxCLevel())) {
    return "cannot write " + path.string() + ": zstd level " + std::to_string(options.zstd_level) +
           " is outside 1 … " + std::to_string(ZSTD_maxCLevel());
  }
  auto state = std::make_unique<State>();
  state->options = options;
  state->path = path;
  if (options.compression == McapCompression::kZstd) {
    state->zstd = ZSTD_createCCtx();
    if (state->zstd == nullptr) {
      return "cannot write " + path.string() + ": out of memory for the zstd compressor";
    }
  }
  int fd = -1;
  do {
    // NOLINTNEXTLINE(*-vararg): open(2)
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    return "cannot create " + path.string() + ": " + mcap::systemReason(errno);
  }
  state->fd = fd;
  state->out.reserve(kFileBufferBytes);
  state->chunk.reserve(std::min<std::size_t>(options.chunk_size_bytes, std::size_t{64} << 20) +
                       4096);

  state->scratch.clear();
  mcap::Encoder e(state->scratch);
  e.bytes(mcap::kMagic.data(), mcap::kMagic.size());
  const std::size_t content = e.beginRecord(mcap::kHeader);
  e.string(options.profile);
  e.string(kLibrary);
  e.endRecord(content);
  state_ = std::move(state);
  if (auto error = state_->emit(state_->scratch)) {
    return error;
  }
  return std::nullopt;
}

std::optional<std::uint16_t> McapWriter::addSchema(std::string_view name, std::string_view encoding,
                                                   std::span<const std::byte> data,
                                                   std::string* error) {
  std::optional<std::string> problem;
  if (!state_) {
    problem = "the MCAP writer is not open";
  } else if (auto refused = state_->usable()) {
    problem = refused;
  } else if (state_->schema_count == kMaxId) {
    problem = "cannot add schema " + std::string(name) + ": the file has 65535 schemas already";
  }
  if (problem) {
    return refuseId(*problem, error);
  }
  State& s = *state_;
  const auto id = static_cast<std::uint16_t>(s.schema_count + 1);
  for (std::vector<std::uint8_t>* target : {&s.chunk, &s.schema_records}) {
    mcap::Encoder e(*target);
    const std::size_t content = e.beginRecord(mcap::kSchema);
    e.u16(id);
    e.string(name);
    e.string(encoding);
    e.u32(static_cast<std::uint32_t>(data.size()));
    e.bytes(data.data(), data.size());
    e.endRecord(content);
  }
  s.schema_count = id;
  return id;
}

std::optional<std::uint16_t> McapWriter::addSchema(std::string_view name, std::string_view encoding,
                                                   std::string_view data, std::string* error) {
  return addSchema(name, encoding, std::as_bytes(std::span<const char>(data.data(), data.size())),
                   error);
}

std::optional<std::uint16_t> McapWriter::addChannel(std::uint16_t schema_id, std::string_view topic,
                                                    std::string_view message_encoding,
                                                    const McapStringMap& metadata,
                                                    std::string* error) {
  std::optional<std::string> problem;
  if (!state_) {
    problem = "the MCAP writer is not open";
  } else if (auto refused = state_->usable()) {
    problem = refused;
  } else if (schema_id > state_->schema_count) {
    problem = "cannot add channel " + std::string(topic) + ": no schema has id " +
              std::to_string(schema_id);
  } else if (state_->channel_count == kMaxId) {
    problem = "cannot add channel " + std::string(topic) + ": the file has 65535 channels already";
  }
  if (problem) {
    return refuseId(*problem, error);
  }
  State& s = *state_;
  const auto id = static_cast<std::uint16_t>(s.channel_count + 1);
  for (std::vector<std::uint8_t>* target : {&s.chunk, &s.channel_records}) {
    mcap::Encoder e(*target);
    const std::size_t content = e.beginRecord(mcap::kChannel);
    e.u16(id);
    e.u16(schema_id);
    e.string(topic);
    e.string(message_encoding);
    encodeStringMap(e, metadata);
    e.endRecord(content);
  }
  s.channel_count = id;
  s.channel_sequence.push_back(0);
  s.channel_messages.push_back(0);
  s.chunk_message_index.resize(std::size_t{id} + 1);
  return id;
}

std::optional<std::string> McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                                             std::uint64_t publish_time_ns,
                                             std::span<const std::byte> data) {
  if (!state_) {
    return std::string("the MCAP writer is not open");
  }
  if (channel_id == 0 || channel_id > state_->channel_count) {
    return writeWithSequence(channel_id, 0, log_time_ns, publish_time_ns, data);
  }
  return writeWithSequence(channel_id, state_->channel_sequence[channel_id], log_time_ns,
                           publish_time_ns, data);
}

std::optional<std::string> McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                                             std::uint64_t publish_time_ns, const void* data,
                                             std::size_t size) {
  return write(channel_id, log_time_ns, publish_time_ns,
               std::span<const std::byte>(static_cast<const std::byte*>(data), size));
}

std::optional<std::string> McapWriter::writeWithSequence(std::uint16_t channel_id,
                                                         std::uint32_t sequence,
                                                         std::uint64_t log_time_ns,
                                                         std::uint64_t publish_time_ns,
                                                         std::span<const std::byte> data) {
  if (!state_) {
    return std::string("the MCAP writer is not open");
  }
  if (auto refused = state_->usable()) {
    return refused;
  }
  State& s = *state_;
  if (channel_id == 0 || channel_id > s.channel_count) {
    return "cannot write a message to " + s.path.string() + ": no channel has id " +
           std::to_string(channel_id);
  }
  s.chunk_message_index[channel_id].emplace_back(log_time_ns, s.chunk.size());
  if (s.chunk_message_index[channel_id].size() == 1) {
    s.chunk_channels.push_back(channel_id);
  }
  mcap::Encoder e(s.chunk);
  e.u8(mcap::kMessage);
  e.u64(mcap::kMessageFixedBytes + data.size());
  e.u16(channel_id);
  e.u32(sequence);
  e.u64(log_time_ns);
  e.u64(publish_time_ns);
  e.bytes(data.data(), data.size());

  if (!s.chunk_has_messages) {
    s.chunk_start_ns = s.chunk_end_ns = log_time_ns;
    s.chunk_has_messages = true;
  } else {
    s.chunk_start_ns = std::min(s.chunk_start_ns, log_time_ns);
    s.chunk_end_ns = std::max(s.chunk_end_ns, log_time_ns);
  }
  if (s.message_count == 0) {
    s.message_start_ns = s.message_end_ns = log_time_ns;
  } else {
    s.message_start_ns = std::min(s.message_start_ns, log_time_ns);
    s.message_end_ns = std::max(s.message_end_ns, log_time_ns);
  }
  ++s.message_count;
  ++s.channel_messages[channel_id];
  s.channel_sequence[channel_id] = sequence + 1;
  if (s.chunk.size() >= s.options.chunk_size_bytes) {
    return s.closeChunk();
  }
  return std::nullopt;
}

std::optional<std::string> McapWriter::addMetadata(std::string_view name,
                                                   const McapStringMap& metadata) {
  if (!state_) {
    return std::string("the MCAP writer is not open");
  }
  if (auto refused = state_->usable()) {
    return refused;
  }
  State& s = *state_;
  // Metadata belongs in the data section, outside chunks: the open chunk follows it.
  s.scratch.clear();
  mcap::Encoder e(s.scratch);
  const std::size_t content = e.beginRecord(mcap::kMetadata);
  e.string(name);
  encodeStringMap(e, metadata);
  e.endRecord(content);
  MetadataIndexEntry index{s.offset, s.scratch.size(), std::string(name)};
  if (auto error = s.emit(s.scratch)) {
    return error;
  }
  s.metadata_indexes.push_back(std::move(index));
  return std::nullopt;
}

std::optional<std::string> McapWriter::close() {
  if (!isOpen()) {
    return std::nullopt;
  }
  State& s = *state_;
  std::optional<std::string> error = s.failure ? s.failure : s.finish();
  if (!error && s.options.fsync_on_close && ::fsync(s.fd) != 0) {
    error = s.fail("cannot write " + s.path.string() + ": fsync: " + mcap::systemReason(errno));
  }
  const int fd = std::exchange(s.fd, -1);
  if (::close(fd) != 0 && errno != EINTR && !error) {
    error = s.fail("cannot write " + s.path.string() + ": close: " + mcap::systemReason(errno));
  }
  return error;
}

bool McapWriter::isOpen() const {
  return state_ && state_->fd >= 0;
}

const std::optional<std::string>& McapWriter::failure() const {
  static const std::optional<std::string> kNone;
  return state_ ? state_->failure : kNone;
}

std::uint64_t McapWriter::messageCount() const {
  return state_ ? state_->message_count : 0;
}

std::uint64_t McapWriter::bytesWritten() const {
  return state_ ? state_->offset : 0;
}

}  // namespace divsnav::log
