// Reads a recording made by the real iac-recorder with the independent
// readers @mcap/core (indexed and streamed) and @foxglove/cdr, and checks it
// against `iac-tool cat`'s JSON lines of the same file (our reader and
// Cyclone's CDR decoder) and against idl/iac.idl:
//   node check_recording.mjs NPM_DIR FILE.mcap CAT.jsonl IAC.idl STEPS
// Every schema is the IDL (omgidl), every channel cdr with its QoS metadata,
// every message (topic, sequence, log and publish times) is the same in the
// same order, the statistics count them all, every Transition decodes
// with @foxglove/cdr to the fields Cyclone decoded, steps 0..STEPS-1 once
// each, and EVERY message decodes as Foxglove decodes it (parseIDL of the
// file's schema, MessageReader of the schema's name, from
// @foxglove/omgidl-parser and -serialization) to exactly the sample
// `iac-tool cat` printed: every field, the DHEADER members of the schema
// (docs/mcap.md, "The schema and Foxglove") left out and enums by their
// lower-case name.
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import path from "node:path";
import { FoxgloveDecoder, sorted } from "./foxglove_decode.mjs";

const [npmDir, file, catFile, idlFile, stepsArg] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(npmDir), "package.json"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const fzstd = require("fzstd");
const { CdrReader } = require("@foxglove/cdr");
const foxglove = new FoxgloveDecoder(require);

const decompressHandlers = {
  zstd: (buffer, size) => fzstd.decompress(buffer, new Uint8Array(Number(size))),
};
let failures = 0;
const check = (cond, what) => {
  if (!cond) {
    failures++;
    if (failures < 30) console.error(`FAIL: ${what}`);
  }
};

const bytes = readFileSync(file);
const idl = readFileSync(idlFile, "utf8");
// Times are 64-bit: taken from the text, not through JSON numbers (doubles).
const cat = readFileSync(catFile, "utf8").split("\n").filter((l) => l.length).map((l) => {
  const j = JSON.parse(l);
  j.recv_ns = l.match(/"recv_ns":(\d+)/)[1];
  j.source_ns = l.match(/"source_ns":(\d+)/)[1];
  return j;
});
const steps = Number(stepsArg);

// Indexed: footer, summary, schemas, channels, statistics.
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
check(reader.schemasById.size === 11, `${reader.schemasById.size} schemas, want 11 (one per stack topic)`);
// The schema is idl/iac.idl plus, right before each of WorldSpec's three
// sequences of structs, its DHEADER member (common/dds/recording_idl.h).
const dheader = /^[ \t]*uint32 (\w+)_dheader;.*\n(?=[ \t]*sequence<\w+> \1;)/gm;
for (const s of reader.schemasById.values()) {
  check(s.encoding === "omgidl", `schema ${s.name}: encoding ${s.encoding}`);
  const text = Buffer.from(s.data).toString("utf8");
  const members = [...text.matchAll(dheader)].map((m) => m[1]).join(",");
  check(members === "motors,sensors,primitives", `schema ${s.name}: DHEADER members ${members}`);
  check(text.replace(dheader, "") === idl, `schema ${s.name}: data is not idl/iac.idl with the DHEADER members`);
  check(s.name.startsWith("iac_msgs::"), `schema name ${s.name}`);
}
for (const c of reader.channelsById.values()) {
  check(c.messageEncoding === "cdr", `channel ${c.topic}: encoding ${c.messageEncoding}`);
  const want = c.topic === "iac/service_status" ? "best_effort" : "reliable";
  check(c.metadata.get("qos.reliability") === want, `channel ${c.topic}: qos.reliability ${c.metadata.get("qos.reliability")}`);
  check(c.metadata.has("qos.durability") && c.metadata.has("qos.history"), `channel ${c.topic}: QoS metadata`);
  check(reader.schemasById.get(c.schemaId).name === c.metadata.get("dds.type_name"), `channel ${c.topic}: schema`);
}
check(reader.statistics.messageCount === BigInt(cat.length),
  `statistics: ${reader.statistics.messageCount} messages, iac-tool cat printed ${cat.length}`);
let indexed = 0;
for await (const _ of reader.readMessages()) indexed++;
check(indexed === cat.length, `indexed reader: ${indexed} messages, want ${cat.length}`);

// Streamed, in file order, CRCs checked.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const channels = new Map();
let i = 0, transitions = 0;
const decoded = {};  // topic -> messages Foxglove decoded to cat's sample
const seen = new Set();
for (let rec; (rec = stream.nextRecord()); ) {
  if (rec.type === "Channel") channels.set(rec.id, rec);
  if (rec.type !== "Message") continue;
  const want = cat[i++];
  const ch = channels.get(rec.channelId);
  if (!want) { check(false, "more messages than iac-tool cat printed"); break; }
  check(ch.topic === want.topic && rec.sequence === want.seq && rec.logTime === BigInt(want.recv_ns) &&
        rec.publishTime === BigInt(want.source_ns), `message ${i}: ${ch.topic}/${rec.sequence} differs from cat's ${want.topic}/${want.seq}`);
  let got;
  try {
    got = foxglove.decode(reader.schemasById.get(ch.schemaId), rec.data);
  } catch (e) {
    check(false, `message ${i} (${ch.topic}/${rec.sequence}): Foxglove's MessageReader: ${e.message}`);
  }
  if (got !== undefined) {
    const same = JSON.stringify(got) === JSON.stringify(sorted(want.sample));
    check(same, `message ${i} (${ch.topic}/${rec.sequence}): Foxglove decoded ${JSON.stringify(got)}, iac-tool cat ${JSON.stringify(want.sample)}`);
    if (same) decoded[ch.topic] = (decoded[ch.topic] ?? 0) + 1;
  }
  if (ch.topic === "iac/transition") {
    const r = new CdrReader(rec.data);
    r.dHeader();
    const t = { run_id: r.string(), step: Number(r.uint64()), sm: Array.from(r.float32Array()), s_next: Array.from(r.float32Array()) };
    const w = want.sample;
    check(t.run_id === w.run_id && t.step === w.step && JSON.stringify(t.sm) === JSON.stringify(w.sm) &&
          JSON.stringify(t.s_next) === JSON.stringify(w.s_next), `transition ${t.step}: @foxglove/cdr ${JSON.stringify(t)} vs ${JSON.stringify(w)}`);
    check(!seen.has(t.step), `transition ${t.step} twice`);
    seen.add(t.step);
    transitions++;
  }
}
check(stream.done(), "the stream reader did not reach the end");
const foxCount = Object.values(decoded).reduce((a, b) => a + b, 0);
check(foxCount === cat.length, `Foxglove's MessageReader decoded ${foxCount} of ${cat.length} messages to cat's samples`);
for (const c of reader.channelsById.values()) {
  check(decoded[c.topic] > 0 || !cat.some((m) => m.topic === c.topic), `no ${c.topic} message decoded by Foxglove`);
}
check(decoded["iac/world_spec"] >= 1, "no WorldSpec decoded by Foxglove");
check(i === cat.length, `stream: ${i} messages, want ${cat.length}`);
check(transitions === steps && [...Array(steps).keys()].every((s) => seen.has(s)),
  `${transitions} transitions, want steps 0..${steps - 1} once each`);
console.log(`${file}: ${cat.length} messages, ${transitions} transitions, ${reader.chunkIndexes.length} chunks checked with @mcap/core and @foxglove/cdr`);
console.log(`Foxglove's MessageReader decoded ${foxCount} of ${cat.length} messages to iac-tool cat's samples: ${JSON.stringify(decoded)}`);
if (failures) {
  console.error(`${failures} check(s) failed`);
  process.exit(1);
}
