// McapMessageIterator: a reader's messages one at a time, in file or log-time order.

#include <zstd.h>

#include <algorithm>
#include <memory>
#include <tuple>
#include <utility>

#include "divsnav/log/mcap_reader.h"
#include "mcap_format.h"
#include "mcap_reader_state.h"

namespace divsnav::log {
using mcap::Unit;
namespace {

/// The largest chunk the reader decompresses (a bound against a damaged size field).
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{4} << 30;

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
        // A damaged size field must not make the reader allocate gigabytes: a frame that
        // states its content size (libzstd's frames do) must agree with the chunk.
        const unsigned long long frame_size =
            ZSTD_getFrameContentSize(records.data(), records.size());
        if (frame_size == ZSTD_CONTENTSIZE_ERROR ||
            (frame_size != ZSTD_CONTENTSIZE_UNKNOWN && frame_size != uncompressed_size)) {
          return reader->problem("damaged Chunk" + where +
                                 ": its zstd frame does not hold the chunk's " +
                                 std::to_string(uncompressed_size) + " bytes");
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
        auto schema = mcap::decodeSchema(content);
        if (!schema) {
          return reader->problem("malformed Schema record" + where);
        }
        if (schema->id != 0) {
          schemas.try_emplace(schema->id, std::move(*schema));
        }
      } else if (opcode == mcap::kChannel) {
        auto channel = mcap::decodeChannel(content);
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
