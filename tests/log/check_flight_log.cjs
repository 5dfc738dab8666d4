// check_flight_log.cjs NODE_DIR FILE.mcap... — reads divsd's flight-log files (segments, a
// dump, divs-sim's log.mcap) with the independent reader (mcap_integrity.cjs: magic, CRCs,
// summary through @mcap/core) and checks what every flight log must hold: each channel JSON with
// a JSON-schema schema that parses, every message valid JSON, the Statistics' per-channel counts
// equal to the messages read through the index, log times never decreasing. Prints one JSON line
// per file — {"file", "ok", "error"?, "messages", "topics": {topic: count}, "schemas": {topic:
// name}, "metadata": [name…], "first_ns", "last_ns"} — for the calling test to assert on, and
// exits 1 when any file fails.
"use strict";
const fs = require("fs");
const { check, readChecked } = require("./mcap_integrity.cjs");

const [nodeDir, ...files] = process.argv.slice(2);
if (!nodeDir || files.length === 0) {
  console.error("usage: check_flight_log.cjs NODE_DIR FILE.mcap...");
  process.exit(2);
}

async function checkFile(file) {
  const { messages: streamMessages, reader, text } = await readChecked(nodeDir, fs.readFileSync(file));
  const stats = reader.statistics;
  check(stats.messageCount === BigInt(streamMessages.length),
        `Statistics: ${stats.messageCount} messages, the file holds ${streamMessages.length}`);
  const topics = {};
  const schemas = {};
  for (const channel of reader.channelsById.values()) {
    check(channel.messageEncoding === "json", `${channel.topic}: encoding ${channel.messageEncoding}`);
    const schema = reader.schemasById.get(channel.schemaId);
    check(schema !== undefined, `${channel.topic}: no schema`);
    check(schema.encoding === "jsonschema", `${channel.topic}: schema encoding ${schema.encoding}`);
    const parsed = JSON.parse(text.decode(schema.data));
    check(parsed.type === "object", `${channel.topic}: the schema is not an object's`);
    check(topics[channel.topic] === undefined, `two channels on ${channel.topic}`);
    topics[channel.topic] = 0;
    schemas[channel.topic] = schema.name;
  }
  let last = -1n;
  let first = -1n;
  let total = 0;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    check(channel !== undefined, `a message on unknown channel ${message.channelId}`);
    check(message.logTime >= last, `log time ${message.logTime} after ${last}`);
    if (first < 0n) first = message.logTime;
    last = message.logTime;
    JSON.parse(text.decode(message.data));  // throws on a payload that is not JSON
    topics[channel.topic]++;
    total++;
  }
  check(BigInt(total) === stats.messageCount, `read ${total}, Statistics say ${stats.messageCount}`);
  for (const channel of reader.channelsById.values()) {
    const counted = stats.channelMessageCounts.get(channel.id) ?? 0n;
    check(counted === BigInt(topics[channel.topic]),
          `${channel.topic}: Statistics count ${counted}, read ${topics[channel.topic]}`);
  }
  const metadata = [];
  for await (const m of reader.readMetadata()) metadata.push(m.name);
  return { file, ok: true, messages: total, topics, schemas, metadata,
           first_ns: Number(first), last_ns: Number(last) };
}

async function main() {
  let failed = false;
  for (const file of files) {
    try {
      console.log(JSON.stringify(await checkFile(file)));
    } catch (error) {
      failed = true;
      console.log(JSON.stringify({ file, ok: false, error: String(error.message ?? error) }));
    }
  }
  process.exit(failed ? 1 : 0);
}

main();
