#include "divsnav/log/mcap_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <utility>

#include "mcap_format.h"
#include "mcap_reader_state.h"

namespace divsnav::log {
namespace mcap {
namespace {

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

}  // namespace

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

}  // namespace mcap

using mcap::Unit;

std::optional<std::string> McapReader::State::open(const McapReaderOptions& options) {
  int raw = -1;
  do {
    raw = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);  // NOLINT(*-vararg): open(2)
  } while (raw < 0 && errno == EINTR);
  if (raw < 0) {
    return "cannot open " + path.string() + ": " + mcap::systemReason(errno);
  }
  fd = mcap::Fd(raw);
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
          auto schema = mcap::decodeSchema(buffer);
          if (!schema) {
            return malformed("Schema");
          }
          if (schema->id != 0) {
            schemas.insert_or_assign(schema->id, std::move(*schema));
          }
        } else if (opcode == mcap::kChannel) {
          auto channel = mcap::decodeChannel(buffer);
          if (!channel) {
            return malformed("Channel");
          }
          channels.insert_or_assign(channel->id, std::move(*channel));
        } else {
          mcap::Decoder d(buffer);
          McapMetadata m;
          m.name = d.string();
          m.metadata = mcap::decodeStringMap(d);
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
        auto schema = mcap::decodeSchema(content);
        if (!schema) {
          return malformed("Schema");
        }
        if (schema->id != 0) {
          summary_schemas.insert_or_assign(schema->id, std::move(*schema));
        }
        break;
      }
      case mcap::kChannel: {
        auto channel = mcap::decodeChannel(content);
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

}  // namespace divsnav::log
