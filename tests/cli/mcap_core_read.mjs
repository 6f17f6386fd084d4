// Reads a file that iac-tool filter or merge wrote with the independent
// reader @mcap/core, indexed (footer, summary, statistics, chunk indexes)
// and streamed (every record, CRCs checked), and checks that it holds
// exactly the messages `iac-tool cat` printed of it, in the same order
// (topic, sequence, log and publish time), every channel with its schema:
//   node mcap_core_read.mjs NPM_DIR FILE.mcap CAT.jsonl
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import path from "node:path";

const [npmDir, file, catFile] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(npmDir), "package.json"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const fzstd = require("fzstd");
const decompressHandlers = {
  zstd: (buffer, size) => fzstd.decompress(buffer, new Uint8Array(Number(size))),
};
let failures = 0;
const check = (cond, what) => {
  if (!cond && ++failures < 20) console.error(`FAIL: ${file}: ${what}`);
};

const bytes = readFileSync(file);
// Times are 64-bit: taken from the text, not through JSON numbers.
const cat = readFileSync(catFile, "utf8").split("\n").filter((l) => l.length).map((l) => ({
  topic: JSON.parse(l).topic,
  seq: JSON.parse(l).seq,
  log: BigInt(l.match(/"recv_ns":(\d+)/)[1]),
  pub: BigInt(l.match(/"source_ns":(\d+)/)[1]),
}));

const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
check(reader.statistics.messageCount === BigInt(cat.length),
  `statistics: ${reader.statistics.messageCount} messages, cat printed ${cat.length}`);
for (const c of reader.channelsById.values()) {
  check(c.schemaId === 0 || reader.schemasById.has(c.schemaId), `channel ${c.topic}: no schema ${c.schemaId}`);
}
let indexed = 0;
for await (const _ of reader.readMessages()) indexed++;
check(indexed === cat.length, `indexed reader: ${indexed} messages, want ${cat.length}`);

const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const channels = new Map();
let i = 0;
for (let rec; (rec = stream.nextRecord()); ) {
  if (rec.type === "Channel") channels.set(rec.id, rec);
  if (rec.type !== "Message") continue;
  const want = cat[i++];
  const ch = channels.get(rec.channelId);
  check(want && ch.topic === want.topic && rec.sequence === want.seq && rec.logTime === want.log &&
        rec.publishTime === want.pub, `message ${i}: ${ch.topic}/${rec.sequence} differs from cat's`);
}
check(stream.done(), "the stream reader did not reach the end");
check(i === cat.length, `stream: ${i} messages, want ${cat.length}`);
console.log(`${file}: ${i} messages, ${reader.channelsById.size} channels, ${reader.chunkIndexes.length} chunks read by @mcap/core`);
if (failures) process.exit(1);
