#include "divsnav/log/mcap_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <tuple>
#include <utility>

#include "mcap_format.h"

namespace divsnav::log {
namespace {

/// The largest chunk the reader decompresses (a bound against a damaged size field).
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{4} << 30;
/// What open() reads at a time when it checks the data section's CRC.
constexpr std::size_t kCrcBlockBytes = std::size_t{1} << 20;

/// A stretch of the data section that holds messages: one Chunk record, or a run of Schema,
/// Channel and Message records outside chunks ("loose").
struct Unit {
  bool chunk = false;
  std::uint64_t offset = 0;  ///< the chunk record's, or the run's first record's
  std::uint64_t length = 0;  ///< the whole chunk record, or the whole run
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::size_t file_order = 0;
  bool has_messages = false;  ///< of a loose run (a chunk's times say it themselves)
};

std::span<const std::byte> asBytes(std::span<const std::uint8_t> s) {
  return std::as_bytes(s);
}

McapStringMap decodeStringMap(mcap::Decoder& d) {
  McapStringMap map;
  mcap::Decoder m(d.prefixed32());
  while (!m.failed() && m.remaining() > 0) {
    std::string key = m.string();
    std::string value = m.string();
    if (!m.failed()) {
      map.emplace(std::move(key), std::move(value));
    }
  }
  if (m.failed()) {
    // A malformed map fails the record that holds it.
    (void)d.bytes(d.remaining() + 1);
  }
  return map;
}

std::optional<McapSchema> decodeSchema(std::span<const std::uint8_t> content) {
  mcap::Decoder d(content);
  McapSchema s;
  s.id = d.u16();
  s.name = d.string();
  s.encoding = d.string();
  const auto data = asBytes(d.bytes(d.u32()));
  s.data.assign(data.begin(), data.end());
  if (d.failed()) {
    return std::nullopt;
  }
  return s;
}

std::optional<McapChannel> decodeChannel(std::span<const std::uint8_t> content) {
  mcap::Decoder d(content);
  McapChannel c;
  c.id = d.u16();
  c.schema_id = d.u16();
  c.topic = d.string();
  c.message_encoding = d.string();
  c.metadata = decodeStringMap(d);
  if (d.failed()) {
    return std::nullopt;
  }
  return c;
}

/// An open file descriptor, closed on destruction.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    std::swap(fd_, other.fd_);
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace

struct McapReader::State {
  std::filesystem::path path;
  Fd fd;
  std::uint64_t size = 0;
  std::string profile;
  std::string library;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::optional<McapStatistics> statistics;
  std::vector<McapMetadata> metadata;
  std::vector<Unit> units;
  std::size_t chunk_count = 0;

  std::string problem(const std::string& what) const { return path.string() + ": " + what; }

  /// Reads \a n bytes at \a at into \a out (resized); a short read is a truncated file.
  std::optional<std::string> readAt(std::uint64_t at, std::uint64_t n,
                                    std::vector<std::uint8_t>& out) const {
    if (at > size || n > size - at) {
      return problem("a record at byte " + std::to_string(at) + " runs past the end of the " +
                     std::to_string(size) + "-byte file (damaged)");
    }
    out.resize(static_cast<std::size_t>(n));
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t got =
          ::pread(fd.get(), out.data() + done, out.size() - done, static_cast<off_t>(at + done));
      if (got < 0) {
        if (errno == EINTR) {
          continue;
        }
        return problem("cannot read: " + mcap::systemReason(errno));
      }
      if (got == 0) {
        return problem("the file ended while it was read (truncated)");
      }
      done += static_cast<std::size_t>(got);
    }
    return std::nullopt;
  }

  std::optional<std::string> crcOf(std::uint64_t from, std::uint64_t to, std::uint32_t& crc,
                                   std::vector<std::uint8_t>& block) const {
    for (std::uint64_t at = from; at < to;) {
      const std::uint64_t n = std::min<std::uint64_t>(kCrcBlockBytes, to - at);
      if (auto error = readAt(at, n, block)) {
        return error;
      }
      crc = mcap::crc32(crc, block.data(), block.size());
      at += n;
    }
    return std::nullopt;
  }

  std::optional<std::string> open(const McapReaderOptions& options);
  std::optional<std::string> scanDataSection(std::uint64_t from, std::uint64_t footer_offset,
                                             std::uint64_t& data_end_offset,
                                             std::uint32_t& data_crc);
  std::optional<std::string> readSummary(std::uint64_t summary_start, std::uint64_t footer_offset,
                                         std::uint32_t summary_crc);
};

std::optional<std::string> McapReader::State::open(const McapReaderOptions& options) {
  int raw;
  do {
    raw = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  } while (raw < 0 && errno == EINTR);
  if (raw < 0) {
    return "cannot open " + path.string() + ": " + mcap::systemReason(errno);
  }
  fd = Fd(raw);
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    return "cannot open " + path.string() + ": " + mcap::systemReason(errno);
  }
  if (!S_ISREG(st.st_mode)) {
    return problem("not a regular file");
  }
  size = static_cast<std::uint64_t>(st.st_size);

  std::vector<std::uint8_t> buffer;
  constexpr std::uint64_t kMagicBytes = mcap::kMagic.size();
  if (size < kMagicBytes) {
    return problem(size == 0 ? "empty file, not an MCAP file" : "too short for an MCAP file");
  }
  if (auto error = readAt(0, kMagicBytes, buffer)) {
    return error;
  }
  if (!std::equal(buffer.begin(), buffer.end(), mcap::kMagic.begin())) {
    return problem("not an MCAP file (no MCAP magic at its start)");
  }
  // The smallest finalized file: magic, an empty Header, a Footer, magic.
  constexpr std::uint64_t kMinBytes =
      kMagicBytes + mcap::kRecordPrefixBytes + 8 + mcap::kFooterRecordBytes + kMagicBytes;
  const std::string unfinalized =
      "truncated or not finalized (no Footer and closing magic at its end): the writer did not "
      "close it";
  if (size < kMinBytes) {
    return problem(unfinalized);
  }
  const std::uint64_t footer_offset = size - kMagicBytes - mcap::kFooterRecordBytes;
  if (auto error = readAt(footer_offset, mcap::kFooterRecordBytes + kMagicBytes, buffer)) {
    return error;
  }
  mcap::Decoder footer(buffer);
  const std::uint8_t footer_opcode = footer.u8();
  const std::uint64_t footer_length = footer.u64();
  const std::uint64_t summary_start = footer.u64();
  const std::uint64_t summary_offset_start = footer.u64();
  const std::uint32_t summary_crc = footer.u32();
  const auto magic = footer.bytes(kMagicBytes);
  if (!std::equal(magic.begin(), magic.end(), mcap::kMagic.begin()) ||
      footer_opcode != mcap::kFooter || footer_length != mcap::kFooterContentBytes) {
    return problem(unfinalized);
  }

  // The Header, first record after the magic.
  if (auto error = readAt(kMagicBytes, mcap::kRecordPrefixBytes, buffer)) {
    return error;
  }
  mcap::Decoder prefix(buffer);
  const std::uint8_t header_opcode = prefix.u8();
  const std::uint64_t header_length = prefix.u64();
  if (header_opcode != mcap::kHeader ||
      header_length > footer_offset - kMagicBytes - mcap::kRecordPrefixBytes) {
    return problem("malformed: no Header record after the magic");
  }
  if (auto error = readAt(kMagicBytes + mcap::kRecordPrefixBytes, header_length, buffer)) {
    return error;
  }
  mcap::Decoder header(buffer);
  profile = header.string();
  library = header.string();
  if (header.failed()) {
    return problem("malformed Header record");
  }
  const std::uint64_t data_start = kMagicBytes + mcap::kRecordPrefixBytes + header_length;

  if (summary_start != 0 && (summary_start < data_start || summary_start > footer_offset)) {
    return problem("malformed Footer: the summary start " + std::to_string(summary_start) +
                   " lies outside the file's records");
  }
  if (summary_offset_start != 0 &&
      (summary_offset_start < data_start || summary_offset_start > footer_offset ||
       (summary_start != 0 && summary_offset_start < summary_start))) {
    return problem("malformed Footer: the summary offset start " +
                   std::to_string(summary_offset_start) + " lies outside the file's records");
  }
  const std::uint64_t data_limit = summary_start != 0          ? summary_start
                                   : summary_offset_start != 0 ? summary_offset_start
                                                               : footer_offset;
  std::uint64_t data_end_offset = 0;
  std::uint32_t data_crc = 0;
  if (auto error = scanDataSection(data_start, data_limit, data_end_offset, data_crc)) {
    return error;
  }
  if (data_end_offset + mcap::kDataEndRecordBytes != data_limit) {
    return problem("malformed: the DataEnd record at byte " + std::to_string(data_end_offset) +
                   " is not the data section's last record");
  }
  if (options.verify_data_section_crc && data_crc != 0) {
    std::uint32_t crc = 0;
    if (auto error = crcOf(0, data_end_offset, crc, buffer)) {
      return error;
    }
    if (crc != data_crc) {
      return problem("damaged: the data section's CRC-32 is " + std::to_string(crc) +
                     ", DataEnd says " + std::to_string(data_crc));
    }
  }
  if (summary_start != 0 || summary_offset_start != 0) {
    if (auto error = readSummary(summary_start != 0 ? summary_start : summary_offset_start,
                                 footer_offset, summary_crc)) {
      return error;
    }
  }
  return std::nullopt;
}

std::optional<std::string> McapReader::State::scanDataSection(std::uint64_t from,
                                                              std::uint64_t limit,
                                                              std::uint64_t& data_end_offset,
                                                              std::uint32_t& data_crc) {
  std::vector<std::uint8_t> buffer;
  bool in_loose_run = false;
  for (std::uint64_t at = from;;) {
    if (at + mcap::kRecordPrefixBytes > limit) {
      return problem("malformed: the data section has no DataEnd record");
    }
    if (auto error = readAt(at, mcap::kRecordPrefixBytes, buffer)) {
      return error;
    }
    mcap::Decoder prefix(buffer);
    const std::uint8_t opcode = prefix.u8();
    const std::uint64_t length = prefix.u64();
    const std::uint64_t content = at + mcap::kRecordPrefixBytes;
    if (length > limit - content) {
      return problem("damaged: the record at byte " + std::to_string(at) + " (opcode " +
                     std::to_string(opcode) + ") claims " + std::to_string(length) +
                     " bytes, past the data section's end");
    }
    const std::uint64_t next = content + length;
    auto malformed = [&](const char* what) {
      return problem(std::string("malformed ") + what + " record at byte " + std::to_string(at));
    };
    const bool loose =
        opcode == mcap::kMessage || opcode == mcap::kSchema || opcode == mcap::kChannel;
    if (loose && !in_loose_run) {
      Unit unit;
      unit.offset = at;
      unit.file_order = units.size();
      units.push_back(unit);
    }
    if (loose) {
      units.back().length = next - units.back().offset;
    }
    in_loose_run = loose;

    switch (opcode) {
      case mcap::kDataEnd: {
        if (length < 4) {
          return malformed("DataEnd");
        }
        if (auto error = readAt(content, 4, buffer)) {
          return error;
        }
        mcap::Decoder d(buffer);
        data_crc = d.u32();
        data_end_offset = at;
        return std::nullopt;
      }
      case mcap::kChunk: {
        if (length < 8 + 8 + 8 + 4) {
          return malformed("Chunk");
        }
        if (auto error = readAt(content, 16, buffer)) {
          return error;
        }
        mcap::Decoder d(buffer);
        Unit unit;
        unit.chunk = true;
        unit.offset = at;
        unit.length = next - at;
        unit.start_ns = d.u64();
        unit.end_ns = d.u64();
        unit.file_order = units.size();
        units.push_back(unit);
        ++chunk_count;
        break;
      }
      case mcap::kMessage: {
        if (length < mcap::kMessageFixedBytes) {
          return malformed("Message");
        }
        if (auto error = readAt(content + 6, 8, buffer)) {
          return error;
        }
        mcap::Decoder d(buffer);
        const std::uint64_t log_time = d.u64();
        Unit& unit = units.back();
        if (!unit.has_messages) {
          unit.start_ns = unit.end_ns = log_time;
          unit.has_messages = true;
        } else {
          unit.start_ns = std::min(unit.start_ns, log_time);
          unit.end_ns = std::max(unit.end_ns, log_time);
        }
        break;
      }
      case mcap::kSchema:
      case mcap::kChannel:
      case mcap::kMetadata: {
        if (auto error = readAt(content, length, buffer)) {
          return error;
        }
        if (opcode == mcap::kSchema) {
          auto schema = decodeSchema(buffer);
          if (!schema) {
            return malformed("Schema");
          }
          if (schema->id != 0) {
            schemas.insert_or_assign(schema->id, std::move(*schema));
          }
        } else if (opcode == mcap::kChannel) {
          auto channel = decodeChannel(buffer);
          if (!channel) {
            return malformed("Channel");
          }
          channels.insert_or_assign(channel->id, std::move(*channel));
        } else {
          mcap::Decoder d(buffer);
          McapMetadata m;
          m.name = d.string();
          m.metadata = decodeStringMap(d);
          if (d.failed()) {
            return malformed("Metadata");
          }
          metadata.push_back(std::move(m));
        }
        break;
      }
      case mcap::kHeader:
      case mcap::kFooter:
        return malformed(opcode == mcap::kHeader ? "second Header" : "early Footer");
      default:  // MessageIndex, Attachment, private and future records: skipped
        break;
    }
    at = next;
  }
}

std::optional<std::string> McapReader::State::readSummary(std::uint64_t summary_start,
                                                          std::uint64_t footer_offset,
                                                          std::uint32_t summary_crc) {
  std::vector<std::uint8_t> summary;
  // The CRC covers the summary through the Footer's summary_offset_start.
  if (auto error = readAt(summary_start,
                          footer_offset + mcap::kRecordPrefixBytes + 16 - summary_start, summary)) {
    return error;
  }
  if (summary_crc != 0) {
    const std::uint32_t crc = mcap::crc32(0, summary.data(), summary.size());
    if (crc != summary_crc) {
      return problem("damaged: the summary's CRC-32 is " + std::to_string(crc) +
                     ", the Footer says " + std::to_string(summary_crc));
    }
  }
  summary.resize(static_cast<std::size_t>(footer_offset - summary_start));
  mcap::Decoder d(summary);
  std::map<std::uint16_t, McapSchema> summary_schemas;
  std::map<std::uint16_t, McapChannel> summary_channels;
  std::size_t chunk_indexes = 0;
  while (d.remaining() > 0) {
    const std::size_t at = d.position();
    const std::uint8_t opcode = d.u8();
    const auto content = d.bytes(d.u64());
    if (d.failed()) {
      return problem("malformed summary record at byte " + std::to_string(summary_start + at));
    }
    auto malformed = [&](const char* what) {
      return problem(std::string("malformed ") + what + " record in the summary at byte " +
                     std::to_string(summary_start + at));
    };
    switch (opcode) {
      case mcap::kSchema: {
        auto schema = decodeSchema(content);
        if (!schema) {
          return malformed("Schema");
        }
        if (schema->id != 0) {
          summary_schemas.insert_or_assign(schema->id, std::move(*schema));
        }
        break;
      }
      case mcap::kChannel: {
        auto channel = decodeChannel(content);
        if (!channel) {
          return malformed("Channel");
        }
        summary_channels.insert_or_assign(channel->id, std::move(*channel));
        break;
      }
      case mcap::kStatistics: {
        mcap::Decoder s(content);
        McapStatistics stats;
        stats.message_count = s.u64();
        stats.schema_count = s.u16();
        stats.channel_count = s.u32();
        stats.attachment_count = s.u32();
        stats.metadata_count = s.u32();
        stats.chunk_count = s.u32();
        stats.message_start_time_ns = s.u64();
        stats.message_end_time_ns = s.u64();
        mcap::Decoder counts(s.prefixed32());
        while (!counts.failed() && counts.remaining() > 0) {
          const std::uint16_t id = counts.u16();
          const std::uint64_t n = counts.u64();
          stats.channel_message_counts[id] = n;
        }
        if (s.failed() || counts.failed()) {
          return malformed("Statistics");
        }
        statistics = std::move(stats);
        break;
      }
      case mcap::kChunkIndex:
        ++chunk_indexes;
        break;
      case mcap::kHeader:
      case mcap::kFooter:
      case mcap::kMessage:
      case mcap::kChunk:
      case mcap::kMessageIndex:
      case mcap::kAttachment:
      case mcap::kMetadata:
      case mcap::kDataEnd:
        return problem("malformed: opcode " + std::to_string(opcode) +
                       " is not allowed in the summary (byte " +
                       std::to_string(summary_start + at) + ")");
      default:  // indexes of attachments and metadata, summary offsets, private records
        break;
    }
  }
  if (chunk_indexes != 0 && chunk_indexes != chunk_count) {
    return problem("damaged: the summary indexes " + std::to_string(chunk_indexes) +
                   " chunks, the data section holds " + std::to_string(chunk_count));
  }
  // The summary's copies complete what the data section outside chunks declared.
  for (auto& [id, schema] : summary_schemas) {
    schemas.insert_or_assign(id, std::move(schema));
  }
  for (auto& [id, channel] : summary_channels) {
    channels.insert_or_assign(id, std::move(channel));
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------

namespace {

struct Entry {
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::uint32_t sequence = 0;
  std::uint16_t channel = 0;
  std::size_t data_offset = 0;
  std::size_t data_size = 0;
};

/// A decoded unit: its uncompressed records and its messages (sorted by log time in log-time
/// order), the next one to hand out.
struct OpenUnit {
  std::vector<std::uint8_t> records;
  std::vector<Entry> entries;
  std::size_t next = 0;
  std::size_t file_order = 0;
};

}  // namespace

struct McapMessageIterator::State {
  const McapReader::State* reader = nullptr;
  McapReadOrder order = McapReadOrder::kLogTime;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::vector<const Unit*> pending;  ///< units not yet opened, in the order they open
  std::size_t next_pending = 0;
  std::vector<std::unique_ptr<OpenUnit>> heap;  ///< open units, least next message on top
  std::unique_ptr<OpenUnit> finished;  ///< the last one drained: its bytes back the last view
  std::vector<std::unique_ptr<OpenUnit>> spare;
  std::vector<std::uint8_t> raw;
  ZSTD_DCtx* zstd = nullptr;
  std::optional<std::string> error;
  bool done = false;

  State() = default;
  ~State() {
    if (zstd != nullptr) {
      ZSTD_freeDCtx(zstd);
    }
  }
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  State(State&&) = delete;
  State& operator=(State&&) = delete;

  /// Heap order: the later (log time, file order) sinks.
  static bool later(const std::unique_ptr<OpenUnit>& a, const std::unique_ptr<OpenUnit>& b) {
    const Entry& x = a->entries[a->next];
    const Entry& y = b->entries[b->next];
    return std::tie(x.log_time, a->file_order) > std::tie(y.log_time, b->file_order);
  }

  bool fail(std::string message) {
    error = std::move(message);
    done = true;
    return false;
  }

  /// Decodes \a unit into \a out: its records (decompressed, CRC-checked) and its messages.
  std::optional<std::string> decode(const Unit& unit, OpenUnit& out) {
    out.entries.clear();
    out.next = 0;
    out.file_order = unit.file_order;
    const std::string where = " at byte " + std::to_string(unit.offset);
    if (!unit.chunk) {
      if (auto e = reader->readAt(unit.offset, unit.length, out.records)) {
        return e;
      }
    } else {
      if (auto e = reader->readAt(unit.offset, unit.length, raw)) {
        return e;
      }
      mcap::Decoder d(raw);
      (void)d.bytes(mcap::kRecordPrefixBytes);
      (void)d.u64();  // message_start_time
      (void)d.u64();  // message_end_time
      const std::uint64_t uncompressed_size = d.u64();
      const std::uint32_t crc = d.u32();
      const std::string compression = d.string();
      const auto records = d.bytes(d.u64());
      if (d.failed()) {
        return reader->problem("malformed Chunk record" + where);
      }
      if (uncompressed_size > kMaxChunkBytes) {
        return reader->problem("damaged Chunk" + where + ": it claims " +
                               std::to_string(uncompressed_size) + " uncompressed bytes");
      }
      if (compression.empty()) {
        if (records.size() != uncompressed_size) {
          return reader->problem("damaged Chunk" + where + ": its sizes disagree");
        }
        out.records.assign(records.begin(), records.end());
      } else if (compression == "zstd") {
        if (zstd == nullptr && (zstd = ZSTD_createDCtx()) == nullptr) {
          return reader->problem("out of memory for the zstd decompressor");
        }
        out.records.resize(static_cast<std::size_t>(uncompressed_size));
        const std::size_t n = ZSTD_decompressDCtx(zstd, out.records.data(), out.records.size(),
                                                  records.data(), records.size());
        if (ZSTD_isError(n) != 0U) {
          return reader->problem("damaged Chunk" + where + ": zstd: " + ZSTD_getErrorName(n));
        }
        if (n != uncompressed_size) {
          return reader->problem("damaged Chunk" + where + ": it decompresses to " +
                                 std::to_string(n) + " bytes, not " +
                                 std::to_string(uncompressed_size));
        }
      } else {
        return reader->problem("Chunk" + where + " uses compression '" + compression +
                               "', which this reader does not support (only zstd and none)");
      }
      if (crc != 0) {
        const std::uint32_t actual = mcap::crc32(0, out.records.data(), out.records.size());
        if (actual != crc) {
          return reader->problem("damaged Chunk" + where + ": CRC-32 of its records is " +
                                 std::to_string(actual) + ", the chunk says " +
                                 std::to_string(crc));
        }
      }
    }

    mcap::Decoder d(out.records);
    while (d.remaining() > 0) {
      const std::size_t at = d.position();
      const std::uint8_t opcode = d.u8();
      const auto content = d.bytes(d.u64());
      if (d.failed()) {
        return reader->problem("malformed record in the chunk" + where + " (offset " +
                               std::to_string(at) + ")");
      }
      if (opcode == mcap::kMessage) {
        mcap::Decoder m(content);
        Entry entry;
        entry.channel = m.u16();
        entry.sequence = m.u32();
        entry.log_time = m.u64();
        entry.publish_time = m.u64();
        if (m.failed()) {
          return reader->problem("malformed Message record" + where);
        }
        entry.data_offset = at + mcap::kRecordPrefixBytes + mcap::kMessageFixedBytes;
        entry.data_size = content.size() - mcap::kMessageFixedBytes;
        out.entries.push_back(entry);
      } else if (opcode == mcap::kSchema) {
        auto schema = decodeSchema(content);
        if (!schema) {
          return reader->problem("malformed Schema record" + where);
        }
        if (schema->id != 0) {
          schemas.try_emplace(schema->id, std::move(*schema));
        }
      } else if (opcode == mcap::kChannel) {
        auto channel = decodeChannel(content);
        if (!channel) {
          return reader->problem("malformed Channel record" + where);
        }
        channels.try_emplace(channel->id, std::move(*channel));
      }
    }
    if (order == McapReadOrder::kLogTime) {
      std::stable_sort(out.entries.begin(), out.entries.end(),
                       [](const Entry& a, const Entry& b) { return a.log_time < b.log_time; });
    }
    return std::nullopt;
  }

  /// Opens the next pending unit onto the heap (an empty one only registers its records).
  bool openNext() {
    const Unit& unit = *pending[next_pending++];
    std::unique_ptr<OpenUnit> open;
    if (!spare.empty()) {
      open = std::move(spare.back());
      spare.pop_back();
    } else {
      open = std::make_unique<OpenUnit>();
    }
    if (auto e = decode(unit, *open)) {
      return fail(std::move(*e));
    }
    if (open->entries.empty()) {
      spare.push_back(std::move(open));
      return true;
    }
    heap.push_back(std::move(open));
    std::push_heap(heap.begin(), heap.end(), later);
    return true;
  }

  bool next(McapMessageView& view) {
    if (done) {
      return false;
    }
    if (finished) {
      spare.push_back(std::move(finished));
    }
    // Open every unit that may hold a message before (or as early as) the heap's least one:
    // in log-time order, those starting no later; in file order, one at a time.
    while (next_pending < pending.size()) {
      const bool needed = heap.empty() || (order == McapReadOrder::kLogTime &&
                                           pending[next_pending]->start_ns <=
                                               heap.front()->entries[heap.front()->next].log_time);
      if (!needed) {
        break;
      }
      if (!openNext()) {
        return false;
      }
    }
    if (heap.empty()) {
      done = true;
      return false;
    }
    std::pop_heap(heap.begin(), heap.end(), later);
    std::unique_ptr<OpenUnit> top = std::move(heap.back());
    heap.pop_back();
    const Entry& entry = top->entries[top->next++];

    const auto channel = channels.find(entry.channel);
    if (channel == channels.end()) {
      return fail(reader->problem("a message on channel " + std::to_string(entry.channel) +
                                  ", which no Channel record declares"));
    }
    const McapSchema* schema = nullptr;
    if (channel->second.schema_id != 0) {
      const auto found = schemas.find(channel->second.schema_id);
      if (found == schemas.end()) {
        return fail(reader->problem("channel " + channel->second.topic + " has schema " +
                                    std::to_string(channel->second.schema_id) +
                                    ", which no Schema record declares"));
      }
      schema = &found->second;
    }
    view.channel = &channel->second;
    view.schema = schema;
    view.sequence = entry.sequence;
    view.log_time_ns = entry.log_time;
    view.publish_time_ns = entry.publish_time;
    view.data = std::as_bytes(
        std::span<const std::uint8_t>(top->records).subspan(entry.data_offset, entry.data_size));
    if (top->next < top->entries.size()) {
      heap.push_back(std::move(top));
      std::push_heap(heap.begin(), heap.end(), later);
    } else {
      finished = std::move(top);
    }
    return true;
  }
};

McapMessageIterator::McapMessageIterator(std::unique_ptr<State> state) : state_(std::move(state)) {}
McapMessageIterator::McapMessageIterator(McapMessageIterator&& other) noexcept = default;
McapMessageIterator& McapMessageIterator::operator=(McapMessageIterator&& other) noexcept = default;
McapMessageIterator::~McapMessageIterator() = default;

bool McapMessageIterator::next(McapMessageView& message) {
  return state_ && state_->next(message);
}

const std::optional<std::string>& McapMessageIterator::error() const {
  static const std::optional<std::string> kNone;
  return state_ ? state_->error : kNone;
}

// ---------------------------------------------------------------------------------------------

McapReader::McapReader() = default;
McapReader::~McapReader() = default;
McapReader::McapReader(McapReader&& other) noexcept = default;
McapReader& McapReader::operator=(McapReader&& other) noexcept = default;

std::optional<std::string> McapReader::open(const std::filesystem::path& path,
                                            const McapReaderOptions& options) {
  auto state = std::make_unique<State>();
  state->path = path;
  if (auto error = state->open(options)) {
    state_.reset();
    return error;
  }
  state_ = std::move(state);
  return std::nullopt;
}

namespace {
const std::string kEmpty;
const std::map<std::uint16_t, McapSchema> kNoSchemas;
const std::map<std::uint16_t, McapChannel> kNoChannels;
const std::optional<McapStatistics> kNoStatistics;
const std::vector<McapMetadata> kNoMetadata;
const std::filesystem::path kNoPath;
}  // namespace

const std::string& McapReader::profile() const {
  return state_ ? state_->profile : kEmpty;
}
const std::string& McapReader::library() const {
  return state_ ? state_->library : kEmpty;
}
const std::map<std::uint16_t, McapSchema>& McapReader::schemas() const {
  return state_ ? state_->schemas : kNoSchemas;
}
const std::map<std::uint16_t, McapChannel>& McapReader::channels() const {
  return state_ ? state_->channels : kNoChannels;
}
const std::optional<McapStatistics>& McapReader::statistics() const {
  return state_ ? state_->statistics : kNoStatistics;
}
const std::vector<McapMetadata>& McapReader::metadata() const {
  return state_ ? state_->metadata : kNoMetadata;
}
std::size_t McapReader::chunkCount() const {
  return state_ ? state_->chunk_count : 0;
}
const std::filesystem::path& McapReader::path() const {
  return state_ ? state_->path : kNoPath;
}

McapMessageIterator McapReader::messages(McapReadOrder order) const {
  auto it = std::make_unique<McapMessageIterator::State>();
  if (!state_) {
    it->done = true;
    it->error = "the MCAP reader is not open";
    return McapMessageIterator(std::move(it));
  }
  it->reader = state_.get();
  it->order = order;
  it->schemas = state_->schemas;
  it->channels = state_->channels;
  for (const Unit& unit : state_->units) {
    it->pending.push_back(&unit);
  }
  if (order == McapReadOrder::kLogTime) {
    std::stable_sort(it->pending.begin(), it->pending.end(),
                     [](const Unit* a, const Unit* b) { return a->start_ns < b->start_ns; });
  }
  return McapMessageIterator(std::move(it));
}

std::optional<std::string> McapReader::forEachMessage(
    McapReadOrder order, const std::function<bool(const McapMessageView&)>& visit) const {
  McapMessageIterator it = messages(order);
  McapMessageView view;
  while (it.next(view)) {
    if (!visit(view)) {
      return std::nullopt;
    }
  }
  return it.error();
}

}  // namespace divsnav::log
