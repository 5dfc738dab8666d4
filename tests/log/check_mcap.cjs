// check_mcap.cjs NODE_DIR FILE.mcap EXPECT.json — reads FILE.mcap with an independent MCAP
// implementation, the npm package @mcap/core (zstd chunks through fzstd), and checks it against
// what the program that wrote it says it holds (EXPECT.json):
//  - the magic, the CRCs and the summary (mcap_integrity.cjs);
//  - the indexed view: header, statistics (counts, per-channel counts, chunks), every
//    channel's topic, encoding, metadata and schema, every chunk's compression, the metadata;
//  - every message read through the index (CRCs validated): its count per channel, log times
//    never decreasing (overall and per channel), its payload naming its topic and index.
// Prints "ok FILE: …" and exits 0, or prints "FAIL FILE: reason" and exits 1.
"use strict";
const fs = require("fs");
const { Failure, check, readChecked, mapToObject } = require("./mcap_integrity.cjs");

const [nodeDir, file, expectFile] = process.argv.slice(2);
if (!nodeDir || !file || !expectFile) {
  console.error("usage: check_mcap.cjs NODE_DIR FILE.mcap EXPECT.json");
  process.exit(2);
}
function sameObject(a, b) {
  return JSON.stringify(Object.entries(a).sort()) === JSON.stringify(Object.entries(b).sort());
}

async function main() {
  const expect = JSON.parse(fs.readFileSync(expectFile, "utf8"));
  const bytes = fs.readFileSync(file);
  const { chunks: streamChunks, messages: streamMessages, reader, text } = await readChecked(nodeDir, bytes);
  check(streamMessages.length === expect.message_count,
        `stream: ${streamMessages.length} messages, expected ${expect.message_count}`);
  for (const chunk of streamChunks) {
    check(chunk.compression === expect.compression,
          `a chunk's compression is '${chunk.compression}', expected '${expect.compression}'`);
    check(chunk.uncompressedCrc !== 0, "a chunk has no CRC");
  }

  check(reader.header.profile === expect.profile, `profile '${reader.header.profile}'`);
  check(reader.header.library === expect.library, `library '${reader.header.library}'`);
  const stats = reader.statistics;
  check(stats.messageCount === BigInt(expect.message_count),
        `Statistics: ${stats.messageCount} messages, expected ${expect.message_count}`);
  check(stats.channelCount === expect.channels.length,
        `Statistics: ${stats.channelCount} channels, expected ${expect.channels.length}`);
  const schemaKeys = new Set(expect.channels.filter((c) => c.schema).map((c) => JSON.stringify(c.schema)));
  check(stats.schemaCount === schemaKeys.size,
        `Statistics: ${stats.schemaCount} schemas, expected ${schemaKeys.size}`);
  check(stats.metadataCount === expect.metadata.length, `Statistics: ${stats.metadataCount} metadata`);
  check(stats.chunkCount === reader.chunkIndexes.length && stats.chunkCount === streamChunks.length,
        `Statistics: ${stats.chunkCount} chunks, ${reader.chunkIndexes.length} chunk indexes, ` +
        `${streamChunks.length} chunks in the file`);
  check(expect.message_count === 0 || reader.chunkIndexes.length > 1,
        "expected the messages spread over several chunks");
  for (const index of reader.chunkIndexes) {
    check(index.compression === expect.compression, `chunk index compression '${index.compression}'`);
  }
  check(reader.channelsById.size === expect.channels.length,
        `${reader.channelsById.size} channels in the summary`);

  const byTopic = new Map();
  for (const want of expect.channels) {
    const found = [...reader.channelsById.values()].filter((c) => c.topic === want.topic);
    check(found.length === 1, `${found.length} channels on ${want.topic}`);
    const channel = found[0];
    check(channel.messageEncoding === want.message_encoding, `${want.topic}: encoding ${channel.messageEncoding}`);
    check(sameObject(mapToObject(channel.metadata), want.metadata), `${want.topic}: metadata differs`);
    if (want.schema === null) {
      check(channel.schemaId === 0, `${want.topic}: schema ${channel.schemaId}, expected none`);
    } else {
      const schema = reader.schemasById.get(channel.schemaId);
      check(schema !== undefined, `${want.topic}: schema ${channel.schemaId} is not in the summary`);
      check(schema.name === want.schema.name, `${want.topic}: schema name ${schema.name}`);
      check(schema.encoding === want.schema.encoding, `${want.topic}: schema encoding ${schema.encoding}`);
      check(text.decode(schema.data) === want.schema.data, `${want.topic}: schema data differs`);
    }
    const counted = stats.channelMessageCounts.get(channel.id) ?? 0n;
    check(counted === BigInt(want.count), `${want.topic}: Statistics counts ${counted}, expected ${want.count}`);
    byTopic.set(want.topic, { channel, want, seen: 0, lastLogTime: -1n });
  }

  const metadata = [];
  for await (const m of reader.readMetadata()) metadata.push({ name: m.name, metadata: mapToObject(m.metadata) });
  check(JSON.stringify(metadata) === JSON.stringify(expect.metadata.map((m) => ({ name: m.name, metadata: mapToObject(new Map(Object.entries(m.metadata))) }))),
        `metadata ${JSON.stringify(metadata)}`);

  // Every message through the index, in log-time order, CRCs validated.
  let total = 0;
  let lastLogTime = -1n;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    total++;
    const channel = reader.channelsById.get(message.channelId);
    check(channel !== undefined, `a message on unknown channel ${message.channelId}`);
    const entry = byTopic.get(channel.topic);
    check(message.logTime >= lastLogTime, `log time ${message.logTime} after ${lastLogTime}`);
    check(message.logTime >= entry.lastLogTime, `${channel.topic}: log time went backwards`);
    lastLogTime = message.logTime;
    entry.lastLogTime = message.logTime;
    const payload = JSON.parse(text.decode(message.data));
    check(payload.topic === channel.topic, `a message of ${payload.topic} on ${channel.topic}`);
    check(payload.i === entry.seen, `${channel.topic}: message ${payload.i} where ${entry.seen} was due`);
    if (expect.sequence_is_index) {
      check(message.sequence === entry.seen, `${channel.topic}: sequence ${message.sequence}, expected ${entry.seen}`);
    }
    entry.seen++;
  }
  check(total === expect.message_count, `read ${total} messages, expected ${expect.message_count}`);
  for (const [topic, entry] of byTopic) {
    check(entry.seen === entry.want.count, `${topic}: read ${entry.seen}, expected ${entry.want.count}`);
  }
  console.log(`ok ${file}: ${total} messages on ${byTopic.size} channels in ${reader.chunkIndexes.length} ` +
              `chunks (${expect.compression || "uncompressed"}); magic, CRCs, summary and order checked by @mcap/core`);
}

main().catch((error) => {
  console.log(`FAIL ${file}: ${error instanceof Failure ? error.message : error.stack}`);
  process.exit(1);
});
