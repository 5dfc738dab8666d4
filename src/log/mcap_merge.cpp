// mergeMcapFiles(): finalized segments → one indexed file, in log-time order.

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "divsnav/log/mcap_reader.h"
#include "mcap_format.h"

namespace divsnav::log {
namespace fs = std::filesystem;
namespace {

/// Output ids for the inputs' schemas and channels, one output channel per (topic, message
/// encoding, schema) whatever input it comes from.
class ChannelMap {
 public:
  explicit ChannelMap(McapWriter& writer) : writer_(writer) {}

  /// The output channel for \a channel (with \a schema) of input \a input.
  std::optional<std::uint16_t> map(std::size_t input, const McapChannel& channel,
                                   const McapSchema* schema, std::string* error) {
    const auto known = by_input_.find({input, channel.id});
    if (known != by_input_.end()) {
      return known->second;
    }
    std::uint16_t schema_id = 0;
    if (schema != nullptr) {
      const std::string data(reinterpret_cast<const char*>(schema->data.data()),
                             schema->data.size());
      auto key = std::make_tuple(schema->name, schema->encoding, data);
      const auto found = schemas_.find(key);
      if (found != schemas_.end()) {
        schema_id = found->second;
      } else {
        const auto id = writer_.addSchema(schema->name, schema->encoding, data, error);
        if (!id) {
          return std::nullopt;
        }
        schema_id = *id;
        schemas_.emplace(std::move(key), schema_id);
      }
    }
    auto key = std::make_tuple(channel.topic, channel.message_encoding, schema_id);
    std::uint16_t channel_id = 0;
    const auto found = channels_.find(key);
    if (found != channels_.end()) {
      channel_id = found->second;
    } else {
      const auto id = writer_.addChannel(schema_id, channel.topic, channel.message_encoding,
                                         channel.metadata, error);
      if (!id) {
        return std::nullopt;
      }
      channel_id = *id;
      channels_.emplace(std::move(key), channel_id);
    }
    by_input_.emplace(std::make_pair(input, channel.id), channel_id);
    return channel_id;
  }

 private:
  McapWriter& writer_;
  std::map<std::tuple<std::string, std::string, std::string>, std::uint16_t> schemas_;
  std::map<std::tuple<std::string, std::string, std::uint16_t>, std::uint16_t> channels_;
  std::map<std::pair<std::size_t, std::uint16_t>, std::uint16_t> by_input_;
};

/// Renames \a from over \a to and makes the rename durable (fsync of the directory).
std::optional<std::string> renameDurably(const fs::path& from, const fs::path& to) {
  if (::rename(from.c_str(), to.c_str()) != 0) {
    return "cannot write " + to.string() + ": renaming " + from.string() +
           " over it: " + mcap::systemReason(errno);
  }
  const fs::path directory = to.parent_path().empty() ? fs::path(".") : to.parent_path();
  // NOLINTNEXTLINE(*-vararg): open(2)
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    return "cannot write " + to.string() +
           ": opening its directory to fsync it: " + mcap::systemReason(errno);
  }
  const int synced = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (synced != 0) {
    return "cannot write " + to.string() + ": fsync of its directory: " + mcap::systemReason(e);
  }
  return std::nullopt;
}

std::optional<std::string> mergeInto(std::span<const fs::path> inputs, McapWriter& writer,
                                     std::uint64_t since_ns) {
  std::vector<McapReader> readers(inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (auto error = readers[i].open(inputs[i])) {
      return "cannot merge: " + *error;
    }
  }
  ChannelMap channels(writer);
  std::string error;
  std::set<std::pair<std::string, McapStringMap>> metadata_written;
  for (std::size_t i = 0; i < readers.size(); ++i) {
    for (const McapMetadata& m : readers[i].metadata()) {
      // Segments of one log each repeat its metadata: the merged file holds each record once.
      if (!metadata_written.emplace(m.name, m.metadata).second) {
        continue;
      }
      if (auto e = writer.addMetadata(m.name, m.metadata)) {
        return e;
      }
    }
    // Every declared channel, so that a topic without messages (after since_ns) stays listed.
    for (const auto& [id, channel] : readers[i].channels()) {
      const McapSchema* schema = nullptr;
      if (channel.schema_id != 0) {
        const auto found = readers[i].schemas().find(channel.schema_id);
        if (found == readers[i].schemas().end()) {
          continue;  // declared in a chunk: mapped when its first message comes
        }
        schema = &found->second;
      }
      if (!channels.map(i, channel, schema, &error)) {
        return error;
      }
    }
  }

  struct Head {
    McapMessageIterator it;
    McapMessageView view;
  };
  std::vector<Head> heads;
  heads.reserve(readers.size());
  // (log time, input) of every input's next message, least first.
  using Key = std::pair<std::uint64_t, std::size_t>;
  std::priority_queue<Key, std::vector<Key>, std::greater<>> queue;
  auto advance = [&](std::size_t i) -> std::optional<std::string> {
    Head& head = heads[i];
    while (head.it.next(head.view)) {
      if (head.view.log_time_ns >= since_ns) {
        queue.emplace(head.view.log_time_ns, i);
        return std::nullopt;
      }
    }
    if (head.it.error()) {
      return "cannot merge: " + *head.it.error();
    }
    return std::nullopt;
  };
  for (std::size_t i = 0; i < readers.size(); ++i) {
    heads.push_back({readers[i].messages(McapReadOrder::kLogTime), {}});
    if (auto e = advance(i)) {
      return e;
    }
  }
  while (!queue.empty()) {
    const std::size_t i = queue.top().second;
    queue.pop();
    const McapMessageView& m = heads[i].view;
    const auto channel = channels.map(i, *m.channel, m.schema, &error);
    if (!channel) {
      return error;
    }
    if (auto e = writer.writeWithSequence(*channel, m.sequence, m.log_time_ns, m.publish_time_ns,
                                          m.data)) {
      return e;
    }
    if (auto e = advance(i)) {
      return e;
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> mergeMcapFiles(std::span<const fs::path> inputs, const fs::path& output,
                                          std::uint64_t since_ns,
                                          const McapWriterOptions& options) {
  if (output.empty() || !output.has_filename()) {
    return "cannot write '" + output.string() + "': not a file name";
  }
  std::string name = ".";
  name += output.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  const fs::path temporary = output.parent_path() / name;

  McapWriterOptions writer_options = options;
  writer_options.fsync_on_close = true;
  McapWriter writer;
  if (auto error = writer.open(temporary, writer_options)) {
    return error;
  }
  std::optional<std::string> error = mergeInto(inputs, writer, since_ns);
  const std::optional<std::string> closed = writer.close();
  if (!error) {
    error = closed;
  }
  if (!error) {
    error = renameDurably(temporary, output);
  }
  if (error) {
    ::unlink(temporary.c_str());
  }
  return error;
}

}  // namespace divsnav::log
