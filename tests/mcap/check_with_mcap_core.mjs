// Reads MCAP files written by our writer with the independent reader
// @mcap/core (npm), and checks every schema, channel (with its metadata),
// message (bytes, sequence, times), attachment, metadata record and the
// statistics against the JSON manifest our fixture wrote next to each file.
//   node check_with_mcap_core.mjs NPM_DIR MANIFEST.json...
// NPM_DIR holds node_modules with @mcap/core and fzstd.
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import path from "node:path";

const [npmDir, ...manifests] = process.argv.slice(2);
if (!npmDir || manifests.length === 0) {
  console.error("usage: node check_with_mcap_core.mjs NPM_DIR MANIFEST.json...");
  process.exit(2);
}
const require = createRequire(path.join(path.resolve(npmDir), "package.json"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const fzstd = require("fzstd");
const { crc32 } = require("@foxglove/crc");

const decompressHandlers = {
  zstd: (buffer, decompressedSize) => fzstd.decompress(buffer, new Uint8Array(Number(decompressedSize))),
};

let failures = 0;
function check(cond, what) {
  if (!cond) {
    failures++;
    console.error(`FAIL: ${what}`);
  }
}
const hex = (u8) => Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength).toString("hex");
const mapToObject = (m) => Object.fromEntries([...m.entries()].sort());
// Compares as JSON with object keys sorted (the manifest's are).
const canonical = (v) =>
  Array.isArray(v)
    ? v.map(canonical)
    : v && typeof v === "object"
      ? Object.fromEntries(Object.keys(v).sort().map((k) => [k, canonical(v[k])]))
      : v;
const sameJson = (a, b) => JSON.stringify(canonical(a)) === JSON.stringify(canonical(b));

function messageKey(m) {
  return `${m.channel_id}/${m.sequence}/${m.log_time}/${m.publish_time}/${m.data_hex}`;
}
function fromRecord(m) {
  return {
    channel_id: m.channelId,
    sequence: m.sequence,
    log_time: m.logTime.toString(),
    publish_time: m.publishTime.toString(),
    data_hex: hex(m.data),
  };
}

function checkSchemasAndChannels(label, schemas, channels, want) {
  check(schemas.size === want.schemas.length, `${label}: ${schemas.size} schemas, want ${want.schemas.length}`);
  for (const s of want.schemas) {
    const got = schemas.get(s.id);
    check(got !== undefined, `${label}: schema ${s.id} missing`);
    if (!got) continue;
    check(got.name === s.name, `${label}: schema ${s.id} name ${got.name}`);
    check(got.encoding === s.encoding, `${label}: schema ${s.id} encoding ${got.encoding}`);
    check(hex(got.data) === s.data_hex, `${label}: schema ${s.id} data differs`);
  }
  check(channels.size === want.channels.length, `${label}: ${channels.size} channels, want ${want.channels.length}`);
  for (const c of want.channels) {
    const got = channels.get(c.id);
    check(got !== undefined, `${label}: channel ${c.id} missing`);
    if (!got) continue;
    check(got.schemaId === c.schema_id, `${label}: channel ${c.id} schema ${got.schemaId}`);
    check(got.topic === c.topic, `${label}: channel ${c.id} topic ${got.topic}`);
    check(got.messageEncoding === c.message_encoding, `${label}: channel ${c.id} encoding ${got.messageEncoding}`);
    check(
      sameJson(mapToObject(got.metadata), Object.fromEntries(Object.entries(c.metadata).sort())),
      `${label}: channel ${c.id} metadata ${JSON.stringify(mapToObject(got.metadata))}`,
    );
  }
}

function checkStatistics(label, st, want) {
  check(st !== undefined, `${label}: no Statistics record`);
  if (!st) return;
  const w = want.statistics;
  check(st.messageCount.toString() === w.message_count, `${label}: messageCount ${st.messageCount}`);
  check(st.schemaCount === w.schema_count, `${label}: schemaCount ${st.schemaCount}`);
  check(st.channelCount === w.channel_count, `${label}: channelCount ${st.channelCount}`);
  check(st.attachmentCount === w.attachment_count, `${label}: attachmentCount ${st.attachmentCount}`);
  check(st.metadataCount === w.metadata_count, `${label}: metadataCount ${st.metadataCount}`);
  check(st.chunkCount === w.chunk_count, `${label}: chunkCount ${st.chunkCount}`);
  check(st.messageStartTime.toString() === w.message_start_time, `${label}: messageStartTime ${st.messageStartTime}`);
  check(st.messageEndTime.toString() === w.message_end_time, `${label}: messageEndTime ${st.messageEndTime}`);
  const counts = Object.fromEntries(
    [...st.channelMessageCounts.entries()].map(([k, v]) => [String(k), v.toString()]).sort(),
  );
  check(
    sameJson(counts, Object.fromEntries(Object.entries(w.channel_message_counts).sort())),
    `${label}: channelMessageCounts ${JSON.stringify(counts)}`,
  );
}

// Linear read of the whole file: every record, CRCs validated.
function streamRead(bytes) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const records = [];
  for (let r; (r = reader.nextRecord()); ) records.push(r);
  return { records, done: reader.done() };
}

async function checkFile(manifestPath) {
  const want = JSON.parse(readFileSync(manifestPath, "utf8"));
  const file = path.join(path.dirname(manifestPath), want.file);
  const bytes = new Uint8Array(readFileSync(file));
  const label = want.file;
  check(bytes.length === want.size, `${label}: size ${bytes.length}, want ${want.size}`);
  const wantKeys = want.messages.map(messageKey);

  // 1. McapStreamReader: the data section in file order.
  {
    const { records, done } = streamRead(bytes);
    check(done, `${label}: stream reader did not reach the footer`);
    const byType = (t) => records.filter((r) => r.type === t);
    check(byType("Header").length === 1, `${label}: header count`);
    const header = byType("Header")[0];
    check(header && header.profile === want.profile && header.library === want.library, `${label}: header`);
    const schemas = new Map(byType("Schema").map((s) => [s.id, s]));
    const channels = new Map(byType("Channel").map((c) => [c.id, c]));
    checkSchemasAndChannels(`${label} (stream)`, schemas, channels, want);
    const got = byType("Message").map((m) => messageKey(fromRecord(m)));
    check(got.length === wantKeys.length, `${label} (stream): ${got.length} messages, want ${wantKeys.length}`);
    check(sameJson(got, wantKeys), `${label} (stream): messages differ from the manifest (order, bytes or times)`);
    checkStatistics(`${label} (stream)`, byType("Statistics")[0], want);
    const atts = byType("Attachment").map((a) => ({
      name: a.name,
      media_type: a.mediaType,
      log_time: a.logTime.toString(),
      create_time: a.createTime.toString(),
      data_hex: hex(a.data),
    }));
    check(sameJson(atts, want.attachments), `${label} (stream): attachments ${JSON.stringify(atts)}`);
    const mds = byType("Metadata").map((m) => ({ name: m.name, metadata: mapToObject(m.metadata) }));
    check(
      sameJson(mds, want.metadata.map((m) => ({ name: m.name, metadata: Object.fromEntries(Object.entries(m.metadata).sort()) }))),
      `${label} (stream): metadata ${JSON.stringify(mds)}`,
    );
    check(byType("ChunkIndex").length === want.statistics.chunk_count, `${label}: chunk index count`);
    check(byType("MessageIndex").length > 0 === want.chunked, `${label}: message indexes present iff chunked`);
    check(byType("DataEnd").length === 1, `${label}: one Data End`);
    check(byType("Footer").length === 1, `${label}: one Footer`);
    check(byType("SummaryOffset").length >= 3, `${label}: summary offsets`);
    for (const ci of byType("ChunkIndex")) {
      check(ci.compression === want.compression, `${label}: chunk compression '${ci.compression}'`);
    }
  }

  // 2. McapIndexedReader: footer, summary (CRC checked), indexes.
  {
    const readable = {
      size: async () => BigInt(bytes.length),
      read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
    };
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    check(reader.header.library === want.library, `${label} (indexed): header`);
    checkSchemasAndChannels(`${label} (indexed)`, reader.schemasById, reader.channelsById, want);
    checkStatistics(`${label} (indexed)`, reader.statistics, want);
    check(reader.chunkIndexes.length === want.statistics.chunk_count, `${label} (indexed): chunk indexes`);
    // The data section CRC in Data End, by @foxglove/crc.
    check(reader.dataSectionCrc !== undefined, `${label} (indexed): no data section CRC`);
    if (reader.dataSectionCrc !== undefined) {
      check(crc32(bytes.subarray(0, Number(reader.dataEndOffset))) === reader.dataSectionCrc,
        `${label} (indexed): data section CRC mismatch`);
    }
    if (want.chunked) {
      // Indexed reading goes through chunk and message indexes (log-time
      // order); compare as sorted lists.
      const got = [];
      for await (const m of reader.readMessages({ validateCrcs: true })) got.push(messageKey(fromRecord(m)));
      check(got.length === wantKeys.length, `${label} (indexed): ${got.length} messages, want ${wantKeys.length}`);
      check(sameJson([...got].sort(), [...wantKeys].sort()), `${label} (indexed): messages differ`);
      const lastLog = want.messages.map((m) => BigInt(m.log_time));
      const mid = lastLog[Math.floor(lastLog.length / 2)];
      let n = 0;
      for await (const m of reader.readMessages({ startTime: mid })) n += m.logTime >= mid ? 1 : 0;
      check(n === lastLog.filter((t) => t >= mid).length, `${label} (indexed): time-range read found ${n}`);
      const topic = want.channels[1].topic;
      let t = 0;
      for await (const m of reader.readMessages({ topics: [topic] })) t += m.channelId === want.channels[1].id ? 1 : 0;
      check(t === want.messages.filter((m) => m.channel_id === want.channels[1].id).length,
        `${label} (indexed): topic read found ${t}`);
    }
    const atts = [];
    for await (const a of reader.readAttachments({ validateCrcs: true })) atts.push(a.name);
    check(sameJson(atts, want.attachments.map((a) => a.name)), `${label} (indexed): attachments ${atts}`);
    const mds = [];
    for await (const m of reader.readMetadata()) mds.push(m.name);
    check(sameJson(mds, want.metadata.map((m) => m.name)), `${label} (indexed): metadata ${mds}`);
  }

  // 3. Prefixes: a file cut short (a crashed recorder) gives @mcap/core, too,
  //    exactly the messages whose chunk or record is complete.
  for (const frac of [0.13, 0.5, 0.77, 0.999]) {
    const cut = Math.floor(bytes.length * frac);
    const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    reader.append(bytes.subarray(0, cut));
    const got = [];
    for (let r; (r = reader.nextRecord()); ) if (r.type === "Message") got.push(messageKey(fromRecord(r)));
    const expect = want.messages.filter((m) => m.complete_at <= cut).map(messageKey);
    check(sameJson(got, expect), `${label}: cut at ${cut}: @mcap/core read ${got.length} messages, want ${expect.length}`);
  }
  console.log(`${label}: ${want.messages.length} messages, ${want.statistics.chunk_count} chunks checked`);
}

for (const m of manifests) {
  try {
    await checkFile(m);
  } catch (e) {
    failures++;
    console.error(`FAIL: ${m}: ${e.stack ?? e}`);
  }
}
if (failures > 0) {
  console.error(`${failures} check(s) failed`);
  process.exit(1);
}
console.log("all files agree with @mcap/core");
