// check_mcap.cjs NODE_DIR FILE.mcap EXPECT.json — reads FILE.mcap with an independent MCAP
// implementation, the npm package @mcap/core (zstd chunks through fzstd), and checks it against
// what the program that wrote it says it holds (EXPECT.json):
//  - the magic at both ends; every record, streamed in file order with chunk CRCs validated;
//  - the DataEnd CRC of the data section and the Footer's CRC of the summary, recomputed here;
//  - the indexed view: header, statistics (counts, per-channel counts, chunks), every
//    channel's topic, encoding, metadata and schema, every chunk's compression, the metadata;
//  - every message read through the index (CRCs validated): its count per channel, log times
//    never decreasing (overall and per channel), its payload naming its topic and index.
// Prints "ok FILE: …" and exits 0, or prints "FAIL FILE: reason" and exits 1.
"use strict";
const fs = require("fs");
const path = require("path");
const { createRequire } = require("module");

const [nodeDir, file, expectFile] = process.argv.slice(2);
if (!nodeDir || !file || !expectFile) {
  console.error("usage: check_mcap.cjs NODE_DIR FILE.mcap EXPECT.json");
  process.exit(2);
}
const requireFromNodeDir = createRequire(path.join(path.resolve(nodeDir), "package.json"));
const { McapStreamReader, McapIndexedReader } = requireFromNodeDir("@mcap/core");
const fzstd = requireFromNodeDir("fzstd");

const MAGIC = Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]);
const decompressHandlers = {
  zstd: (buffer, size) => fzstd.decompress(buffer, new Uint8Array(Number(size))),
};

// CRC-32 (ISO-HDLC, as zlib's crc32()), written here so the check does not trust the writer's.
const CRC_TABLE = (() => {
  const table = new Uint32Array(256);
  for (let n = 0; n < 256; n++) {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    table[n] = c >>> 0;
  }
  return table;
})();
function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

class Failure extends Error {}
function check(condition, message) {
  if (!condition) throw new Failure(message);
}
function mapToObject(map) {
  return Object.fromEntries([...map.entries()].sort());
}
function sameObject(a, b) {
  return JSON.stringify(Object.entries(a).sort()) === JSON.stringify(Object.entries(b).sort());
}

async function main() {
  const expect = JSON.parse(fs.readFileSync(expectFile, "utf8"));
  const bytes = fs.readFileSync(file);
  const text = new TextDecoder();

  // Magic at both ends.
  check(bytes.length >= 2 * MAGIC.length, `only ${bytes.length} bytes`);
  check(bytes.subarray(0, 8).equals(MAGIC), "no MCAP magic at the start");
  check(bytes.subarray(bytes.length - 8).equals(MAGIC), "no MCAP magic at the end");

  // Every record in file order, chunk CRCs validated.
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  stream.append(bytes);
  const records = [];
  for (let record; (record = stream.nextRecord()); ) records.push(record);
  check(stream.done(), `the stream reader did not reach the end (${stream.bytesRemaining()} bytes left)`);
  check(records[0].type === "Header", `first record is ${records[0].type}`);
  check(records[records.length - 1].type === "Footer", "last record is not the Footer");
  const dataEnds = records.filter((r) => r.type === "DataEnd");
  check(dataEnds.length === 1, `${dataEnds.length} DataEnd records`);
  const streamChunks = records.filter((r) => r.type === "Chunk");
  const streamMessages = records.filter((r) => r.type === "Message");
  check(streamMessages.length === expect.message_count,
        `stream: ${streamMessages.length} messages, expected ${expect.message_count}`);
  for (const chunk of streamChunks) {
    check(chunk.compression === expect.compression,
          `a chunk's compression is '${chunk.compression}', expected '${expect.compression}'`);
    check(chunk.uncompressedCrc !== 0, "a chunk has no CRC");
  }

  // The CRCs of the data section and of the summary, recomputed.
  const footer = records[records.length - 1];
  const summaryStart = Number(footer.summaryStart);
  check(summaryStart > 0, "the file has no summary section");
  const dataEndOffset = summaryStart - 13;
  check(bytes[dataEndOffset] === 0x0f, "no DataEnd record right before the summary");
  const dataCrc = crc32(bytes.subarray(0, dataEndOffset));
  check(dataEnds[0].dataSectionCrc !== 0, "DataEnd has no CRC");
  check(dataCrc === dataEnds[0].dataSectionCrc,
        `data section CRC ${dataCrc}, DataEnd says ${dataEnds[0].dataSectionCrc}`);
  const summaryCrc = crc32(bytes.subarray(summaryStart, bytes.length - 8 - 4));
  check(footer.summaryCrc !== 0, "the Footer has no summary CRC");
  check(summaryCrc === footer.summaryCrc,
        `summary CRC ${summaryCrc}, the Footer says ${footer.summaryCrc}`);

  // The indexed view (the summary; Initialize checks the summary CRC itself too).
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  check(reader.header.profile === expect.profile, `profile '${reader.header.profile}'`);
  check(reader.header.library === expect.library, `library '${reader.header.library}'`);
  const stats = reader.statistics;
  check(stats !== undefined, "no Statistics record");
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
