// check_flight_log.cjs NODE_DIR FILE.mcap... — reads divsd's flight-log files (segments, a
// dump, divs-sim's log.mcap) with the independent reader (mcap_integrity.cjs: magic, CRCs,
// summary through @mcap/core) and checks what every flight log must hold: each channel JSON with
// a JSON-schema schema that parses, every message valid JSON, the Statistics' per-channel counts
// equal to the messages read through the index, log times never decreasing. Prints one JSON line
// per file — {"file", "ok", "error"?, "messages", "topics": {topic: count}, "schemas": {topic:
// name}, "metadata": [name…], "first_ns", "last_ns", "phases": {topic: {teach, replay}},
// "can_directions": {rx, tx}, "route_events": [{event, route, frames}], "metadata_values":
// {name: {key: value}}} — for the calling test to assert on, and exits 1 when any file fails.
// A foxglove.RawImage must be mono8 with step = width and width × height bytes of data; a
// foxglove.CompressedImage a JPEG (its data starts with the SOI marker). A divsnav.* message has
// no field (nested objects' included) that its schema does not declare.
"use strict";
const fs = require("fs");
const { check, readChecked } = require("./mcap_integrity.cjs");

const [nodeDir, ...files] = process.argv.slice(2);
if (!nodeDir || files.length === 0) {
  console.error("usage: check_flight_log.cjs NODE_DIR FILE.mcap...");
  process.exit(2);
}

// Throws when \a payload holds a key \a schema's properties do not declare, at any depth.
function checkDeclared(topic, payload, schema, path) {
  if (schema === undefined || schema.properties === undefined || payload === null ||
      typeof payload !== "object" || Array.isArray(payload)) {
    return;
  }
  for (const key of Object.keys(payload)) {
    const field = schema.properties[key];
    check(field !== undefined, `${topic}: field ${path}${key} is not in the schema`);
    checkDeclared(topic, payload[key], field, `${path}${key}.`);
  }
}

async function checkFile(file) {
  const { messages: streamMessages, reader, text } = await readChecked(nodeDir, fs.readFileSync(file));
  const stats = reader.statistics;
  check(stats.messageCount === BigInt(streamMessages.length),
        `Statistics: ${stats.messageCount} messages, the file holds ${streamMessages.length}`);
  const topics = {};
  const schemas = {};
  const parsedSchemas = {};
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
    parsedSchemas[channel.topic] = parsed;
  }
  let last = -1n;
  let first = -1n;
  let total = 0;
  const phases = {};
  const canDirections = {};
  const routeEvents = [];
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    check(channel !== undefined, `a message on unknown channel ${message.channelId}`);
    check(message.logTime >= last, `log time ${message.logTime} after ${last}`);
    if (first < 0n) first = message.logTime;
    last = message.logTime;
    const payload = JSON.parse(text.decode(message.data));  // throws when not JSON
    topics[channel.topic]++;
    if (typeof payload.phase === "string") {
      phases[channel.topic] ??= { teach: 0, replay: 0 };
      phases[channel.topic][payload.phase] = (phases[channel.topic][payload.phase] ?? 0) + 1;
    }
    const schemaName = schemas[channel.topic];
    if (schemaName.startsWith("divsnav.")) {
      checkDeclared(channel.topic, payload, parsedSchemas[channel.topic], "");
    }
    if (schemaName === "foxglove.RawImage") {
      check(payload.encoding === "mono8", `${channel.topic}: encoding ${payload.encoding}`);
      check(payload.step === payload.width, `${channel.topic}: step ${payload.step}`);
      const bytes = Buffer.from(payload.data, "base64");
      check(bytes.length === payload.width * payload.height,
            `${channel.topic}: ${bytes.length} bytes for ${payload.width} x ${payload.height}`);
    } else if (schemaName === "foxglove.CompressedImage") {
      const bytes = Buffer.from(payload.data, "base64");
      check(payload.format === "jpeg" && bytes[0] === 0xff && bytes[1] === 0xd8,
            `${channel.topic}: not a JPEG`);
    }
    if (channel.topic === "/can/frames") {
      canDirections[payload.direction] = (canDirections[payload.direction] ?? 0) + 1;
    } else if (channel.topic === "/daemon/route") {
      routeEvents.push({ event: payload.event, route: payload.route, frames: payload.frames });
    }
    total++;
  }
  check(BigInt(total) === stats.messageCount, `read ${total}, Statistics say ${stats.messageCount}`);
  for (const channel of reader.channelsById.values()) {
    const counted = stats.channelMessageCounts.get(channel.id) ?? 0n;
    check(counted === BigInt(topics[channel.topic]),
          `${channel.topic}: Statistics count ${counted}, read ${topics[channel.topic]}`);
  }
  const metadata = [];
  const metadataValues = {};
  for await (const m of reader.readMetadata()) {
    metadata.push(m.name);
    metadataValues[m.name] = Object.fromEntries(m.metadata);
  }
  return { file, ok: true, messages: total, topics, schemas, metadata,
           first_ns: Number(first), last_ns: Number(last), phases,
           can_directions: canDirections, route_events: routeEvents,
           metadata_values: metadataValues };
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
