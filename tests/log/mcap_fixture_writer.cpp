// mcap_fixture_writer DIR — writes MCAP files with McapWriter (and mergeMcapFiles) for the
// independent reader (check_mcap.cjs, @mcap/core) to check, each FILE.mcap with a
// FILE.expect.json that says what the program put in it: header, compression, channels with
// their schema and message count, metadata. Message i on a topic is the JSON text
// {"topic": TOPIC, "i": i, ...}, logged at non-decreasing times per topic; the topics interleave
// with one lagging behind, so chunks overlap in time.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "divsnav/log/mcap_reader.h"
#include "divsnav/log/mcap_writer.h"

namespace {
namespace fs = std::filesystem;
using divsnav::log::McapCompression;
using divsnav::log::McapStringMap;
using divsnav::log::McapWriter;
using divsnav::log::McapWriterOptions;
using nlohmann::json;

struct SchemaSpec {
  std::string name;
  std::string encoding;
  std::string data;
};

struct ChannelSpec {
  std::string topic;
  int schema;  ///< index into the schemas, -1: none
  std::string message_encoding;
  McapStringMap metadata;
  int count;             ///< messages in one file
  std::uint64_t lag_ns;  ///< logged this much behind the others
};

const std::vector<SchemaSpec> kSchemas = {
    {"divsnav.msg.Odometry", "jsonschema",
     R"({"type":"object","properties":{"topic":{"type":"string"},"i":{"type":"integer"}}})"},
    {"divsnav.msg.DriftEstimate", "jsonschema", R"({"type":"object","title":"drift"})"},
};

const std::vector<ChannelSpec> kChannels = {
    {"/odometry", 0, "json", {{"unit", "m"}}, 300, 0},
    {"/drift", 1, "json", {}, 120, 3'000'000},
    {"/events", -1, "json", {{"kind", "log"}, {"level", "info"}}, 17, 0},
    {"/quiet", 0, "json", {}, 0, 0},
};

const McapStringMap kBuild = {{"version", "0.1.0"}, {"writer", "mcap_fixture_writer"}};

/// Writes messages [first, first + count) of every channel (message i of a channel at
/// 1 ms + i · period, the period spreading its count over the same span).
bool writeFile(const fs::path& path, McapCompression compression, int first_fraction, int fractions,
               bool with_metadata) {
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = 4096;
  McapWriter writer;
  std::string error;
  if (auto e = writer.open(path, options)) {
    std::cerr << *e << "\n";
    return false;
  }
  if (with_metadata) {
    if (auto e = writer.addMetadata("build", kBuild)) {
      std::cerr << *e << "\n";
      return false;
    }
  }
  std::vector<std::uint16_t> schema_ids;
  for (const SchemaSpec& s : kSchemas) {
    const auto id = writer.addSchema(s.name, s.encoding, s.data, &error);
    if (!id) {
      std::cerr << error << "\n";
      return false;
    }
    schema_ids.push_back(*id);
  }
  std::vector<std::uint16_t> channel_ids;
  for (const ChannelSpec& c : kChannels) {
    const std::uint16_t schema = c.schema < 0 ? 0 : schema_ids[static_cast<std::size_t>(c.schema)];
    const auto id = writer.addChannel(schema, c.topic, c.message_encoding, c.metadata, &error);
    if (!id) {
      std::cerr << error << "\n";
      return false;
    }
    channel_ids.push_back(*id);
  }
  // Interleave: step through a common time axis, each channel emitting its due messages.
  constexpr std::uint64_t kSpanNs = 1'000'000'000;
  std::vector<int> next(kChannels.size());
  for (std::size_t k = 0; k < kChannels.size(); ++k) {
    next[k] = kChannels[k].count * first_fraction / fractions;
  }
  for (int step = 0; step < 1000; ++step) {
    for (std::size_t k = 0; k < kChannels.size(); ++k) {
      const ChannelSpec& c = kChannels[k];
      const int last = c.count * (first_fraction + 1) / fractions;
      while (next[k] < last && next[k] * 1000 / std::max(c.count, 1) <= step) {
        const int i = next[k]++;
        const std::uint64_t t = 1'000'000 + kSpanNs * static_cast<std::uint64_t>(i) /
                                                static_cast<std::uint64_t>(c.count);
        const std::uint64_t log_time = t + 5'000'000 - c.lag_ns;
        const std::string payload = json{
            {"topic", c.topic},
            {"i", i},
            {"pad", std::string(static_cast<std::size_t>(i % 40),
                                'x')}}.dump();
        if (auto e = writer.write(channel_ids[k], log_time, t, payload.data(), payload.size())) {
          std::cerr << *e << "\n";
          return false;
        }
      }
    }
  }
  if (auto e = writer.close()) {
    std::cerr << *e << "\n";
    return false;
  }
  return true;
}

/// The expectations of a file with \a counts messages per channel (by topic).
bool writeExpectations(const fs::path& path, const std::string& compression,
                       const std::vector<int>& counts, bool with_metadata, bool sequences) {
  json channels = json::array();
  std::uint64_t total = 0;
  for (std::size_t k = 0; k < kChannels.size(); ++k) {
    const ChannelSpec& c = kChannels[k];
    json schema = nullptr;
    if (c.schema >= 0) {
      const SchemaSpec& s = kSchemas[static_cast<std::size_t>(c.schema)];
      schema = {{"name", s.name}, {"encoding", s.encoding}, {"data", s.data}};
    }
    channels.push_back({{"topic", c.topic},
                        {"message_encoding", c.message_encoding},
                        {"metadata", c.metadata},
                        {"schema", schema},
                        {"count", counts[k]}});
    total += static_cast<std::uint64_t>(counts[k]);
  }
  json metadata = json::array();
  if (with_metadata) {
    metadata.push_back({{"name", "build"}, {"metadata", kBuild}});
  }
  const json expect = {{"profile", ""},
                       {"library", "divsnav"},
                       {"compression", compression},
                       {"message_count", total},
                       {"channels", channels},
                       {"metadata", metadata},
                       {"sequence_is_index", sequences}};
  std::ofstream out(path.string() + ".expect.json");
  out << expect.dump(2) << "\n";
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: mcap_fixture_writer DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::vector<int> full;
  std::vector<int> none;
  for (const ChannelSpec& c : kChannels) {
    full.push_back(c.count);
    none.push_back(0);
  }
  bool ok = writeFile(dir / "zstd.mcap", McapCompression::kZstd, 0, 1, true) &&
            writeExpectations(dir / "zstd.mcap", "zstd", full, true, true) &&
            writeFile(dir / "none.mcap", McapCompression::kNone, 0, 1, true) &&
            writeExpectations(dir / "none.mcap", "", full, true, true);

  // No messages, no channels: still a valid, indexed file.
  McapWriter empty;
  ok = ok && !empty.open(dir / "empty.mcap") && !empty.close();
  json expect = {{"profile", ""},
                 {"library", "divsnav"},
                 {"compression", "zstd"},
                 {"message_count", 0},
                 {"channels", json::array()},
                 {"metadata", json::array()},
                 {"sequence_is_index", true}};
  std::ofstream(dir / "empty.mcap.expect.json") << expect.dump(2) << "\n";

  // Two segments (the first with metadata) merged: every topic's messages continue.
  const std::vector<fs::path> segments = {dir / "segment0.mcap", dir / "segment1.mcap"};
  ok = ok && writeFile(segments[0], McapCompression::kZstd, 0, 2, true) &&
       writeFile(segments[1], McapCompression::kZstd, 1, 2, false);
  if (ok) {
    McapWriterOptions options;
    options.chunk_size_bytes = 4096;
    if (auto e = divsnav::log::mergeMcapFiles(segments, dir / "merged.mcap", 0, options)) {
      std::cerr << *e << "\n";
      ok = false;
    }
  }
  ok = ok && writeExpectations(dir / "merged.mcap", "zstd", full, true, false);
  if (!ok) {
    std::cerr << "mcap_fixture_writer: failed\n";
    return 1;
  }
  return 0;
}
