#include <array>
#include <string>

#include "divsnav/log/flight_log.h"
#include "flight_log_json.h"

namespace divsnav::log {

struct FlightLogFile::State {
  McapWriter writer;
  JpegEncoder jpeg;
  std::array<std::uint16_t, 32> channel_ids{};  // by RecordType; 0: not added yet
  std::string json;
  std::uint64_t malformed = 0;
};

FlightLogFile::FlightLogFile() : state_(std::make_unique<State>()) {}
FlightLogFile::~FlightLogFile() = default;
FlightLogFile::FlightLogFile(FlightLogFile&&) noexcept = default;
FlightLogFile& FlightLogFile::operator=(FlightLogFile&&) noexcept = default;

std::optional<std::string> FlightLogFile::open(const std::filesystem::path& path,
                                               const FlightLogMetadata& metadata,
                                               const McapWriterOptions& options) {
  state_->channel_ids.fill(0);
  state_->malformed = 0;
  if (auto e = state_->writer.open(path, options)) {
    return e;
  }
  for (const auto& [name, map] : metadata) {
    if (auto e = state_->writer.addMetadata(name, map)) {
      return e;
    }
  }
  return std::nullopt;
}

std::optional<std::string> FlightLogFile::write(std::span<const std::byte> record) {
  State& s = *state_;
  RecordType type{};
  std::int64_t timestamp_ns = 0;
  if (!encodeRecord(record, s.jpeg, type, timestamp_ns, s.json)) {
    ++s.malformed;
    return std::nullopt;
  }
  const auto index = static_cast<std::size_t>(type);
  if (s.channel_ids[index] == 0) {
    const ChannelDescription* channel = channelOf(type);
    std::string error;
    const auto schema =
        s.writer.addSchema(channel->schema_name, "jsonschema", channel->schema_json, &error);
    if (!schema) {
      return error;
    }
    const auto id = s.writer.addChannel(*schema, channel->topic, "json", {}, &error);
    if (!id) {
      return error;
    }
    s.channel_ids[index] = *id;
  }
  const auto time = static_cast<std::uint64_t>(timestamp_ns < 0 ? 0 : timestamp_ns);
  return s.writer.write(s.channel_ids[index], time, time, s.json.data(), s.json.size());
}

std::optional<std::string> FlightLogFile::addMetadata(std::string_view name,
                                                      const McapStringMap& metadata) {
  return state_->writer.addMetadata(name, metadata);
}

std::optional<std::string> FlightLogFile::close() {
  return state_->writer.close();
}

bool FlightLogFile::isOpen() const {
  return state_->writer.isOpen();
}

std::uint64_t FlightLogFile::messageCount() const {
  return state_->writer.messageCount();
}

std::uint64_t FlightLogFile::bytesWritten() const {
  return state_->writer.bytesWritten();
}

std::uint64_t FlightLogFile::malformedRecords() const {
  return state_->malformed;
}

}  // namespace divsnav::log
