// McapWriter, McapReader and mergeMcapFiles(): round trips through the reader, damage and
// truncation refused, empty files, merging, and the writer's errors as values (disk full).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <tuple>
#include <vector>

#include "divsnav/log/mcap_reader.h"
#include "divsnav/log/mcap_writer.h"
#include "scratch_dir.h"

namespace divsnav::log {
namespace {
namespace fs = std::filesystem;

/// A fresh directory per test, removed afterwards (kept when the test failed).
class McapTest : public ::testing::Test {
 protected:
  const test::ScratchDir dir_{"divsnav-mcap"};
};

/// What a test wrote, to compare with what the reader gives back.
struct Written {
  std::string topic;
  std::uint32_t sequence;
  std::uint64_t log_time_ns;
  std::uint64_t publish_time_ns;
  std::string payload;
  bool operator==(const Written&) const = default;
};

std::vector<Written> readAll(const McapReader& reader, McapReadOrder order,
                             std::optional<std::string>* error = nullptr) {
  std::vector<Written> out;
  auto result = reader.forEachMessage(order, [&](const McapMessageView& m) {
    out.push_back({m.channel->topic, m.sequence, m.log_time_ns, m.publish_time_ns,
                   std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size())});
    return true;
  });
  if (error != nullptr) {
    *error = result;
  } else {
    EXPECT_FALSE(result) << *result;
  }
  return out;
}

std::string fileBytes(const fs::path& path) {
  std::string bytes(static_cast<std::size_t>(fs::file_size(path)), '\0');
  std::ifstream in(path, std::ios::binary);
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::span<const std::byte> bytesOf(const std::string& s) {
  return std::as_bytes(std::span<const char>(s.data(), s.size()));
}

/// Writes \a messages on channels named by their topics (declared in first-seen order; topics
/// starting "/raw" get no schema), with \a options; returns the writer's first error.
std::optional<std::string> writeFile(const fs::path& path, const std::vector<Written>& messages,
                                     const McapWriterOptions& options = {}) {
  McapWriter writer;
  if (auto error = writer.open(path, options)) {
    return error;
  }
  std::string error;
  const auto schema = writer.addSchema("test.Sample", "jsonschema", R"({"type":"object"})", &error);
  if (!schema) {
    return error;
  }
  std::map<std::string, std::uint16_t> ids;
  for (const Written& m : messages) {
    if (!ids.contains(m.topic)) {
      const std::uint16_t schema_id = m.topic.starts_with("/raw") ? 0 : *schema;
      const auto id = writer.addChannel(schema_id, m.topic, "json", {{"origin", m.topic}}, &error);
      if (!id) {
        return error;
      }
      ids[m.topic] = *id;
    }
    if (auto e = writer.writeWithSequence(ids[m.topic], m.sequence, m.log_time_ns,
                                          m.publish_time_ns, bytesOf(m.payload))) {
      return e;
    }
  }
  return writer.close();
}

/// \a n messages over topics /a, /b, /raw, log times \a t0 + 1000·i with some out of order.
std::vector<Written> sampleMessages(int n, std::uint64_t t0, const std::string& tag = "") {
  std::vector<Written> out;
  const char* topics[] = {"/a", "/b", "/raw"};
  std::map<std::string, std::uint32_t> sequence;
  for (int i = 0; i < n; ++i) {
    const std::string topic = topics[i % 3];
    // Every 7th message is logged 2.5 µs late: chunks overlap in time, files too.
    const std::uint64_t t = t0 + 1000 * static_cast<std::uint64_t>(i) - (i % 7 == 6 ? 2500 : 0);
    out.push_back({topic, sequence[topic]++, t, t + 10,
                   tag + "payload " + std::to_string(i) + std::string(i % 50, 'x')});
  }
  return out;
}

std::vector<Written> sortedByLogTime(std::vector<Written> v) {
  std::stable_sort(v.begin(), v.end(), [](const Written& a, const Written& b) {
    return a.log_time_ns < b.log_time_ns;
  });
  return v;
}

class McapRoundTrip : public McapTest, public ::testing::WithParamInterface<McapCompression> {};

TEST_P(McapRoundTrip, EveryMessageComesBackInFileAndLogTimeOrder) {
  // GIVEN 600 messages on three channels, small chunks (many of them, overlapping in time)
  const auto messages = sampleMessages(600, 1'000'000);
  McapWriterOptions options;
  options.compression = GetParam();
  options.chunk_size_bytes = 2000;
  const fs::path path = dir_ / "round.mcap";
  ASSERT_FALSE(writeFile(path, messages, options));

  // WHEN it is read back
  McapReader reader;
  auto error = reader.open(path);
  ASSERT_FALSE(error) << *error;

  // THEN the header, the channels, the schema and the statistics are those written
  EXPECT_EQ(reader.profile(), "");
  EXPECT_EQ(reader.library(), "divsnav");
  ASSERT_EQ(reader.schemas().size(), 1U);
  const McapSchema& schema = reader.schemas().begin()->second;
  EXPECT_EQ(schema.name, "test.Sample");
  EXPECT_EQ(schema.encoding, "jsonschema");
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(schema.data.data()), schema.data.size()),
            R"({"type":"object"})");
  ASSERT_EQ(reader.channels().size(), 3U);
  std::map<std::string, std::uint64_t> expected_counts;
  for (const Written& m : messages) {
    ++expected_counts[m.topic];
  }
  ASSERT_TRUE(reader.statistics());
  const McapStatistics& stats = *reader.statistics();
  EXPECT_EQ(stats.message_count, messages.size());
  EXPECT_EQ(stats.channel_count, 3U);
  EXPECT_EQ(stats.schema_count, 1U);
  EXPECT_GT(reader.chunkCount(), 10U);
  EXPECT_EQ(stats.chunk_count, reader.chunkCount());
  const auto [min_it, max_it] = std::minmax_element(
      messages.begin(), messages.end(),
      [](const Written& a, const Written& b) { return a.log_time_ns < b.log_time_ns; });
  EXPECT_EQ(stats.message_start_time_ns, min_it->log_time_ns);
  EXPECT_EQ(stats.message_end_time_ns, max_it->log_time_ns);
  for (const auto& [id, channel] : reader.channels()) {
    EXPECT_EQ(channel.message_encoding, "json");
    EXPECT_EQ(channel.metadata.at("origin"), channel.topic);
    EXPECT_EQ(channel.schema_id, channel.topic == "/raw" ? 0 : schema.id);
    EXPECT_EQ(stats.channel_message_counts.at(id), expected_counts[channel.topic]);
  }
  // AND every message comes back, in the order written and in log-time order
  EXPECT_EQ(readAll(reader, McapReadOrder::kFile), messages);
  EXPECT_EQ(readAll(reader, McapReadOrder::kLogTime), sortedByLogTime(messages));
}

TEST_P(McapRoundTrip, AMessageLargerThanAChunkAndMetadataRoundTrip) {
  McapWriterOptions options;
  options.compression = GetParam();
  options.chunk_size_bytes = 100;
  const fs::path path = dir_ / "big.mcap";
  McapWriter writer;
  ASSERT_FALSE(writer.open(path, options));
  ASSERT_FALSE(writer.addMetadata("build", {{"version", "0.1.0"}, {"compiler", "g++"}}));
  const auto channel = writer.addChannel(0, "/frames", "raw");
  ASSERT_TRUE(channel);
  std::string big(3'000'000, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) {
    big[i] = static_cast<char>((i * 7919) % 251);
  }
  ASSERT_FALSE(writer.write(*channel, 5, 5, big.data(), big.size()));
  ASSERT_FALSE(writer.write(*channel, 6, 6, "tail", 4));
  ASSERT_FALSE(writer.addMetadata("config", {}));
  EXPECT_EQ(writer.messageCount(), 2U);
  ASSERT_FALSE(writer.close());
  EXPECT_EQ(writer.bytesWritten(), fs::file_size(path));

  McapReader reader;
  auto error = reader.open(path);
  ASSERT_FALSE(error) << *error;
  ASSERT_EQ(reader.metadata().size(), 2U);
  EXPECT_EQ(reader.metadata()[0].name, "build");
  EXPECT_EQ(reader.metadata()[0].metadata,
            (McapStringMap{{"compiler", "g++"}, {"version", "0.1.0"}}));
  EXPECT_EQ(reader.metadata()[1].name, "config");
  EXPECT_TRUE(reader.metadata()[1].metadata.empty());
  EXPECT_EQ(reader.statistics()->metadata_count, 2U);
  const auto read = readAll(reader, McapReadOrder::kLogTime);
  ASSERT_EQ(read.size(), 2U);
  EXPECT_EQ(read[0].payload, big);
  EXPECT_EQ(read[0].sequence, 0U);
  EXPECT_EQ(read[1].payload, "tail");
  EXPECT_EQ(read[1].sequence, 1U);
  if (GetParam() == McapCompression::kZstd) {
    EXPECT_LT(fs::file_size(path), big.size());  // compressed
  }
}

INSTANTIATE_TEST_SUITE_P(Compression, McapRoundTrip,
                         ::testing::Values(McapCompression::kZstd, McapCompression::kNone),
                         [](const auto& param_info) {
                           return param_info.param == McapCompression::kZstd ? "zstd" : "none";
                         });

TEST_F(McapTest, AFileWithoutMessagesIsValid) {
  const fs::path empty = dir_ / "empty.mcap";
  McapWriter writer;
  ASSERT_FALSE(writer.open(empty));
  ASSERT_FALSE(writer.close());
  const fs::path declared = dir_ / "declared.mcap";
  ASSERT_FALSE(writer.open(declared));
  ASSERT_TRUE(writer.addChannel(0, "/quiet", "json"));
  ASSERT_FALSE(writer.close());

  for (const fs::path& path : {empty, declared}) {
    McapReader reader;
    auto error = reader.open(path);
    ASSERT_FALSE(error) << *error;
    ASSERT_TRUE(reader.statistics());
    EXPECT_EQ(reader.statistics()->message_count, 0U);
    EXPECT_EQ(reader.statistics()->message_start_time_ns, 0U);
    EXPECT_TRUE(readAll(reader, McapReadOrder::kLogTime).empty());
  }
  McapReader reader;
  ASSERT_FALSE(reader.open(declared));
  ASSERT_EQ(reader.channels().size(), 1U);
  EXPECT_EQ(reader.channels().begin()->second.topic, "/quiet");
}

/// Little-endian record bytes, built here by hand from the specification (not by the writer).
struct Bytes {
  std::string b;
  Bytes& u8(unsigned v) {
    b.push_back(static_cast<char>(v));
    return *this;
  }
  Bytes& le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      b.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
    }
    return *this;
  }
  Bytes& str(const std::string& s) {
    le(s.size(), 4);
    b += s;
    return *this;
  }
  Bytes& record(unsigned opcode, const Bytes& content) {
    u8(opcode);
    le(content.b.size(), 8);
    b += content.b;
    return *this;
  }
};

Bytes message(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time,
              const std::string& data) {
  Bytes m;
  m.le(channel, 2).le(sequence, 4).le(log_time, 8).le(log_time, 8);
  m.b += data;
  return m;
}

TEST_F(McapTest, AnUnindexedFileWithLooseMessagesAndAChunkIsRead) {
  // GIVEN a conforming file without summary (Footer all zero, DataEnd without CRC): a schema,
  // a channel and messages outside chunks, metadata, then an uncompressed chunk without CRC
  // that declares a second channel, then one more loose message
  Bytes f;
  f.b.assign("\x89MCAP0\r\n", 8);
  f.record(0x01, Bytes().str("").str("hand"));
  f.record(0x03, Bytes().le(1, 2).str("S").str("jsonschema").str("{}"));
  f.record(0x04, Bytes().le(1, 2).le(1, 2).str("/loose").str("json").le(0, 4));
  f.record(0x05, message(1, 0, 300, "m0"));
  f.record(0x05, message(1, 1, 100, "m1"));
  f.record(0x0C, Bytes().str("note").le(12, 4).str("k").str("vvv"));
  Bytes records;
  records.record(0x04, Bytes().le(2, 2).le(0, 2).str("/chunked").str("raw").le(0, 4));
  records.record(0x05, message(2, 0, 200, "c0"));
  records.record(0x05, message(2, 1, 50, "c1"));
  Bytes chunk;
  chunk.le(50, 8).le(200, 8).le(records.b.size(), 8).le(0, 4).str("");
  chunk.le(records.b.size(), 8);
  chunk.b += records.b;
  f.record(0x06, chunk);
  f.record(0x05, message(1, 2, 250, "m2"));
  f.record(0x0F, Bytes().le(0, 4));
  f.record(0x02, Bytes().le(0, 8).le(0, 8).le(0, 4));
  f.b.append("\x89MCAP0\r\n", 8);
  const fs::path path = dir_ / "hand.mcap";
  writeBytes(path, f.b);

  // WHEN it is read
  McapReader reader;
  auto error = reader.open(path);
  ASSERT_FALSE(error) << *error;

  // THEN the loose declarations, the metadata and every message come back, in both orders
  EXPECT_EQ(reader.library(), "hand");
  EXPECT_FALSE(reader.statistics());
  EXPECT_EQ(reader.chunkCount(), 1U);
  ASSERT_EQ(reader.channels().size(), 1U);  // the chunk's channel is known once it is read
  ASSERT_EQ(reader.metadata().size(), 1U);
  EXPECT_EQ(reader.metadata()[0].metadata, (McapStringMap{{"k", "vvv"}}));
  const std::vector<Written> file_order = {{"/loose", 0, 300, 300, "m0"},
                                           {"/loose", 1, 100, 100, "m1"},
                                           {"/chunked", 0, 200, 200, "c0"},
                                           {"/chunked", 1, 50, 50, "c1"},
                                           {"/loose", 2, 250, 250, "m2"}};
  EXPECT_EQ(readAll(reader, McapReadOrder::kFile), file_order);
  EXPECT_EQ(readAll(reader, McapReadOrder::kLogTime), sortedByLogTime(file_order));
}

TEST_F(McapTest, ATruncatedOrUnfinalizedFileIsRefused) {
  const fs::path path = dir_ / "whole.mcap";
  McapWriterOptions options;
  options.chunk_size_bytes = 500;
  ASSERT_FALSE(writeFile(path, sampleMessages(100, 0), options));
  const std::string whole = fileBytes(path);
  // Cut anywhere — in the footer, the summary, a chunk, the header — the file is refused.
  for (const std::size_t keep : {whole.size() - 1, whole.size() - 8, whole.size() - 30,
                                 whole.size() / 2, std::size_t{40}, std::size_t{8}}) {
    const fs::path cut = dir_ / "cut.mcap";
    writeBytes(cut, whole.substr(0, keep));
    McapReader reader;
    const auto error = reader.open(cut);
    ASSERT_TRUE(error) << "kept " << keep << " of " << whole.size();
    EXPECT_NE(error->find("not finalized"), std::string::npos) << *error;
    EXPECT_NE(error->find(cut.string()), std::string::npos) << *error;
  }
  // A writer's file before close() (its buffer flushed, no index yet) is refused the same way.
  McapWriter writer;
  const fs::path open_path = dir_ / "open.mcap";
  options.chunk_size_bytes = 100;
  options.compression = McapCompression::kNone;  // the chunk goes to the file as it is
  ASSERT_FALSE(writer.open(open_path, options));
  const auto channel = writer.addChannel(0, "/a", "raw");
  ASSERT_TRUE(channel);
  const std::string payload(300'000, 'p');
  ASSERT_FALSE(writer.write(*channel, 1, 1, payload.data(), payload.size()));
  ASSERT_GT(fs::file_size(open_path), 0U);
  McapReader reader;
  auto error = reader.open(open_path);
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("not finalized"), std::string::npos) << *error;
  ASSERT_FALSE(writer.close());
  error = reader.open(open_path);
  EXPECT_FALSE(error) << *error;

  // Not MCAP at all.
  writeBytes(dir_ / "text.mcap", "hello, this is not an MCAP file at all, is it?");
  error = reader.open(dir_ / "text.mcap");
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("not an MCAP file"), std::string::npos) << *error;
  error = reader.open(dir_ / "missing.mcap");
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("No such file"), std::string::npos) << *error;
}

TEST_F(McapTest, DamageIsDetectedByTheCrcs) {
  // GIVEN an uncompressed file whose payloads can be found in it
  McapWriterOptions options;
  options.compression = McapCompression::kNone;
  options.chunk_size_bytes = 400;
  const fs::path path = dir_ / "good.mcap";
  ASSERT_FALSE(writeFile(path, sampleMessages(60, 0, "MARK"), options));
  const std::string good = fileBytes(path);
  const std::size_t payload = good.find("MARKpayload 31");
  ASSERT_NE(payload, std::string::npos);

  // WHEN one payload byte in a chunk flips
  std::string bad = good;
  bad[payload + 5] ^= 0x01;
  const fs::path damaged = dir_ / "damaged.mcap";
  writeBytes(damaged, bad);

  // THEN the data section's CRC refuses the file at open()
  McapReader reader;
  auto error = reader.open(damaged);
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("data section's CRC"), std::string::npos) << *error;
  // AND without that check the chunk's own CRC refuses it when its chunk is read
  McapReaderOptions lax;
  lax.verify_data_section_crc = false;
  error = reader.open(damaged, lax);
  ASSERT_FALSE(error) << *error;
  std::optional<std::string> read_error;
  const auto read = readAll(reader, McapReadOrder::kFile, &read_error);
  ASSERT_TRUE(read_error);
  EXPECT_NE(read_error->find("CRC-32 of its records"), std::string::npos) << *read_error;
  EXPECT_LT(read.size(), 60U);

  // AND a flipped byte in the summary (the last channel's topic) fails the summary's CRC
  bad = good;
  const std::size_t summary_topic = good.rfind("/raw");
  ASSERT_NE(summary_topic, std::string::npos);
  bad[summary_topic + 1] = 'R';
  writeBytes(damaged, bad);
  error = reader.open(damaged);
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("summary's CRC"), std::string::npos) << *error;
}

TEST_F(McapTest, DamageInACompressedChunkIsDetected) {
  McapWriterOptions options;
  options.chunk_size_bytes = 4000;
  const fs::path path = dir_ / "good.mcap";
  ASSERT_FALSE(writeFile(path, sampleMessages(300, 0), options));
  std::string bad = fileBytes(path);
  // A byte in the middle of the first chunk's compressed records (after its 9 + 40 bytes of
  // header fields, past the file's magic and Header).
  bad[bad.find("zstd") + 4 + 8 + 200] ^= 0x40;
  const fs::path damaged = dir_ / "damaged.mcap";
  writeBytes(damaged, bad);
  McapReader reader;
  McapReaderOptions lax;
  lax.verify_data_section_crc = false;
  ASSERT_FALSE(reader.open(damaged, lax));
  std::optional<std::string> read_error;
  (void)readAll(reader, McapReadOrder::kLogTime, &read_error);
  ASSERT_TRUE(read_error);
  EXPECT_NE(read_error->find("damaged Chunk"), std::string::npos) << *read_error;
}

TEST_F(McapTest, AnyFlippedByteIsReadSafely) {
  // GIVEN small files, compressed and not, WHEN any one byte of them is flipped, THEN the
  // reader refuses the file or reads it, never reading out of bounds (the ASan build checks),
  // and a refusal names the file.
  for (const McapCompression compression : {McapCompression::kZstd, McapCompression::kNone}) {
    McapWriterOptions options;
    options.compression = compression;
    options.chunk_size_bytes = 300;
    const fs::path path = dir_ / "small.mcap";
    ASSERT_FALSE(writeFile(path, sampleMessages(12, 0), options));
    const std::string good = fileBytes(path);
    McapReaderOptions lax;
    lax.verify_data_section_crc = false;  // let the damage reach the chunk decoder
    int refused = 0;
    for (std::size_t i = 0; i < good.size(); ++i) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ 0x5A);
      // A new file each time: rewriting a truncated one makes ext4 flush it to disk on close.
      const fs::path damaged = dir_ / ("flipped" + std::to_string(i) + ".mcap");
      writeBytes(damaged, bad);
      McapReader reader;
      std::optional<std::string> error = reader.open(damaged, lax);
      if (!error) {
        (void)readAll(reader, McapReadOrder::kLogTime, &error);
      }
      if (error) {
        ++refused;
        EXPECT_NE(error->find(damaged.string()), std::string::npos) << *error;
      }
      fs::remove(damaged);
    }
    // Most bytes are covered by a CRC or a structure check.
    EXPECT_GT(refused, static_cast<int>(good.size() / 2));
  }
}

TEST_F(McapTest, MergingThreeFilesKeepsEveryMessageInLogTimeOrder) {
  // GIVEN three segments overlapping in time, the same topics in each, one topic only in the
  // third and one topic whose schema differs in the second
  std::vector<std::vector<Written>> segments = {sampleMessages(200, 0, "s0 "),
                                                sampleMessages(150, 120'000, "s1 "),
                                                sampleMessages(100, 260'000, "s2 ")};
  segments[2].push_back({"/only-here", 0, 5, 5, "early"});
  std::vector<fs::path> inputs;
  McapWriterOptions options;
  options.chunk_size_bytes = 1500;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    inputs.push_back(dir_ / ("segment" + std::to_string(i) + ".mcap"));
    ASSERT_FALSE(writeFile(inputs.back(), segments[i], options));
  }
  {
    // The second file's /b has another schema: it must stay a channel of its own.
    McapWriter writer;
    ASSERT_FALSE(writer.open(inputs[1], options));
    const auto other = writer.addSchema("test.Other", "jsonschema", R"({"type":"array"})");
    ASSERT_TRUE(other);
    const auto b = writer.addChannel(*other, "/b", "json");
    ASSERT_TRUE(b);
    for (const Written& m : segments[1]) {
      ASSERT_FALSE(writer.writeWithSequence(*b, m.sequence, m.log_time_ns, m.publish_time_ns,
                                            bytesOf(m.payload)));
    }
    ASSERT_FALSE(writer.close());
    for (Written& m : segments[1]) {
      m.topic = "/b";
    }
  }

  // WHEN they are merged
  const fs::path merged = dir_ / "merged.mcap";
  auto error = mergeMcapFiles(inputs, merged);
  ASSERT_FALSE(error) << *error;

  // THEN every message is there once, in log-time order (ties: input order)
  std::vector<Written> all;
  for (const auto& s : segments) {
    const auto sorted = sortedByLogTime(s);
    all.insert(all.end(), sorted.begin(), sorted.end());
  }
  McapReader reader;
  error = reader.open(merged);
  ASSERT_FALSE(error) << *error;
  const auto read = readAll(reader, McapReadOrder::kFile);
  EXPECT_EQ(read, sortedByLogTime(all));
  EXPECT_EQ(readAll(reader, McapReadOrder::kLogTime), read);
  EXPECT_EQ(reader.statistics()->message_count, all.size());
  // AND the channels are one per topic and schema
  std::multiset<std::string> topics;
  for (const auto& [id, channel] : reader.channels()) {
    topics.insert(channel.topic);
  }
  EXPECT_EQ(topics, (std::multiset<std::string>{"/a", "/b", "/b", "/raw", "/only-here"}));
  EXPECT_EQ(reader.schemas().size(), 2U);
  EXPECT_FALSE(fs::exists(dir_ / (".merged.mcap.tmp." + std::to_string(::getpid()))));
}

TEST_F(McapTest, MergeKeepsEachDistinctMetadataRecordOnce) {
  // GIVEN three segments of one log, each starting with the same two metadata records, the last
  // with one of its own as well
  std::vector<fs::path> inputs;
  for (int i = 0; i < 3; ++i) {
    inputs.push_back(dir_ / ("meta" + std::to_string(i) + ".mcap"));
    McapWriter writer;
    ASSERT_FALSE(writer.open(inputs.back()));
    ASSERT_FALSE(writer.addMetadata("divsd", {{"program", "divsd"}}));
    ASSERT_FALSE(writer.addMetadata("config", {{"divsd.toml", "[log]\n"}}));
    if (i == 2) {
      ASSERT_FALSE(writer.addMetadata("config", {{"divsd.toml", "[loop]\n"}}));
    }
    ASSERT_FALSE(writer.close());
  }
  // WHEN they are merged
  ASSERT_FALSE(mergeMcapFiles(inputs, dir_ / "meta-merged.mcap"));
  // THEN each distinct record is there once, in the order first seen
  McapReader reader;
  ASSERT_FALSE(reader.open(dir_ / "meta-merged.mcap"));
  ASSERT_EQ(reader.metadata().size(), 3U);
  EXPECT_EQ(reader.metadata()[0].name, "divsd");
  EXPECT_EQ(reader.metadata()[1].metadata.at("divsd.toml"), "[log]\n");
  EXPECT_EQ(reader.metadata()[2].metadata.at("divsd.toml"), "[loop]\n");
}

TEST_F(McapTest, MergeSinceKeepsOnlyLaterMessages) {
  const std::vector<fs::path> inputs = {dir_ / "a.mcap", dir_ / "b.mcap"};
  const auto a = sampleMessages(90, 0);
  const auto b = sampleMessages(90, 50'000);
  ASSERT_FALSE(writeFile(inputs[0], a));
  ASSERT_FALSE(writeFile(inputs[1], b));
  const std::uint64_t since = 70'000;
  auto error = mergeMcapFiles(inputs, dir_ / "since.mcap", since);
  ASSERT_FALSE(error) << *error;

  std::vector<Written> expected;
  for (const auto* s : {&a, &b}) {
    for (const Written& m : sortedByLogTime(*s)) {
      if (m.log_time_ns >= since) {
        expected.push_back(m);
      }
    }
  }
  ASSERT_FALSE(expected.empty());
  McapReader reader;
  ASSERT_FALSE(reader.open(dir_ / "since.mcap"));
  EXPECT_EQ(readAll(reader, McapReadOrder::kLogTime), sortedByLogTime(expected));
  EXPECT_EQ(reader.channels().size(), 3U);  // declared channels stay, messages or not
}

TEST_F(McapTest, MergeRefusesADamagedInputAndLeavesNoOutput) {
  const std::vector<fs::path> inputs = {dir_ / "a.mcap", dir_ / "cut.mcap"};
  ASSERT_FALSE(writeFile(inputs[0], sampleMessages(10, 0)));
  ASSERT_FALSE(writeFile(inputs[1], sampleMessages(10, 0)));
  const std::string whole = fileBytes(inputs[1]);
  writeBytes(inputs[1], whole.substr(0, whole.size() - 3));
  const auto error = mergeMcapFiles(inputs, dir_ / "out.mcap");
  ASSERT_TRUE(error);
  EXPECT_NE(error->find(inputs[1].string()), std::string::npos) << *error;
  EXPECT_FALSE(fs::exists(dir_ / "out.mcap"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

TEST_F(McapTest, ADiskFullIsAnErrorNeverACrash) {
  // /dev/full refuses every write with ENOSPC.
  McapWriter writer;
  McapWriterOptions options;
  options.compression = McapCompression::kNone;  // each 1 MiB chunk reaches the file
  ASSERT_FALSE(writer.open("/dev/full", options));
  const auto channel = writer.addChannel(0, "/a", "raw");
  ASSERT_TRUE(channel);
  const std::string payload(4096, 'z');
  std::optional<std::string> first;
  for (int i = 0; i < 2000 && !first; ++i) {
    first =
        writer.write(*channel, static_cast<std::uint64_t>(i), 0, payload.data(), payload.size());
  }
  ASSERT_TRUE(first) << "8 MB written to /dev/full without an error";
  EXPECT_NE(first->find("No space left on device"), std::string::npos) << *first;
  EXPECT_NE(first->find("/dev/full"), std::string::npos) << *first;
  // Every later call reports the same error; close() too, and the writer is closed.
  EXPECT_EQ(writer.write(*channel, 1, 1, payload.data(), 1), first);
  EXPECT_EQ(writer.addMetadata("m", {}), first);
  EXPECT_EQ(writer.failure(), first);
  EXPECT_EQ(writer.close(), first);
  EXPECT_FALSE(writer.isOpen());
}

TEST_F(McapTest, MisuseIsRefusedWithAnError) {
  McapWriter writer;
  EXPECT_TRUE(writer.write(1, 0, 0, "x", 1));
  std::string error;
  EXPECT_FALSE(writer.addChannel(0, "/a", "raw", {}, &error));
  EXPECT_NE(error.find("not open"), std::string::npos) << error;
  EXPECT_FALSE(writer.close());  // closing a closed writer does nothing

  ASSERT_FALSE(writer.open(dir_ / "f.mcap"));
  EXPECT_FALSE(writer.addChannel(3, "/a", "raw", {}, &error));
  EXPECT_NE(error.find("no schema has id 3"), std::string::npos) << error;
  const auto unknown = writer.write(7, 0, 0, "x", 1);
  ASSERT_TRUE(unknown);
  EXPECT_NE(unknown->find("no channel has id 7"), std::string::npos) << *unknown;
  ASSERT_FALSE(writer.close());

  McapWriterOptions bad;
  bad.chunk_size_bytes = 0;
  EXPECT_TRUE(writer.open(dir_ / "g.mcap", bad));
  bad.chunk_size_bytes = 10;
  bad.zstd_level = 99;
  EXPECT_TRUE(writer.open(dir_ / "g.mcap", bad));
  const auto denied = writer.open(dir_ / "no-such-dir" / "h.mcap");
  ASSERT_TRUE(denied);
  EXPECT_NE(denied->find("No such file"), std::string::npos) << *denied;
}

}  // namespace
}  // namespace divsnav::log
