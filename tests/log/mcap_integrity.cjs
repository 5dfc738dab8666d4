// mcap_integrity.cjs — the checks every MCAP file the project writes must pass, read by an
// independent implementation (the npm package @mcap/core, zstd through fzstd): the magic at
// both ends, every record streamed in file order with chunk CRCs validated, the DataEnd CRC of
// the data section and the Footer's CRC of the summary recomputed here, and the indexed view
// opened (which checks the summary CRC again). Used by check_mcap.cjs and check_flight_log.cjs.
"use strict";
const path = require("path");
const { createRequire } = require("module");

const MAGIC = Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]);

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

// Returns { records, chunks, messages, reader, text } for the file's bytes, or throws Failure.
async function readChecked(nodeDir, bytes) {
  const requireFromNodeDir = createRequire(path.join(path.resolve(nodeDir), "package.json"));
  const { McapStreamReader, McapIndexedReader } = requireFromNodeDir("@mcap/core");
  const fzstd = requireFromNodeDir("fzstd");
  const decompressHandlers = {
    zstd: (buffer, size) => fzstd.decompress(buffer, new Uint8Array(Number(size))),
  };
  check(bytes.length >= 2 * MAGIC.length, `only ${bytes.length} bytes`);
  check(bytes.subarray(0, 8).equals(MAGIC), "no MCAP magic at the start");
  check(bytes.subarray(bytes.length - 8).equals(MAGIC), "no MCAP magic at the end");

  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  stream.append(bytes);
  const records = [];
  for (let record; (record = stream.nextRecord()); ) records.push(record);
  check(stream.done(), `the stream reader did not reach the end (${stream.bytesRemaining()} bytes left)`);
  check(records[0].type === "Header", `first record is ${records[0].type}`);
  check(records[records.length - 1].type === "Footer", "last record is not the Footer");
  const dataEnds = records.filter((r) => r.type === "DataEnd");
  check(dataEnds.length === 1, `${dataEnds.length} DataEnd records`);
  const chunks = records.filter((r) => r.type === "Chunk");
  const messages = records.filter((r) => r.type === "Message");
  for (const chunk of chunks) check(chunk.uncompressedCrc !== 0, "a chunk has no CRC");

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

  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  check(reader.statistics !== undefined, "no Statistics record");
  return { records, chunks, messages, reader, text: new TextDecoder() };
}

function mapToObject(map) {
  return Object.fromEntries([...map.entries()].sort());
}

module.exports = { Failure, check, readChecked, mapToObject };
