// Foxglove's decoding of a recording's messages, as Foxglove does it for
// message encoding cdr and schema encoding omgidl: parseIDL
// (@foxglove/omgidl-parser) of the schema's data, then
// `new MessageReader(schema.name, definitions)`
// (@foxglove/omgidl-serialization). check_recording.mjs imports
// FoxgloveDecoder; run on its own,
//   node foxglove_decode.mjs NPM_DIR FILE.mcap CAT.jsonl
// it decodes every message of FILE and compares it, in file order, with the
// sample `iac-tool cat FILE` printed (CAT.jsonl); exit 1 on any difference.
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

// `decode(schema, bytes)`: the message as iac-tool cat prints it: 64-bit
// integers as numbers (exact below 2^53, else it throws), typed arrays as
// arrays, enums by their lower-case name, the schema's `<name>_dheader`
// members (docs/mcap.md, "The schema and Foxglove") left out, keys sorted.
export class FoxgloveDecoder {
  constructor(require) {
    this.parseIDL = require("@foxglove/omgidl-parser").parseIDL;
    this.MessageReader = require("@foxglove/omgidl-serialization").MessageReader;
    this.bySchema = new Map();
  }

  decode(schema, bytes) {
    const t = this.typesOf(schema);
    return plain(t.reader.readMessage(bytes), t, schema.name);
  }

  typesOf(schema) {
    if (!this.bySchema.has(schema.id)) {
      const defs = this.parseIDL(Buffer.from(schema.data).toString("utf8"));
      const enums = new Map(defs.filter((d) => d.aggregatedKind === "module").map((d) => [d.name,
        new Map(d.definitions.filter((c) => c.isConstant).map((c) => [c.value, c.name.toLowerCase()]))]));
      const structs = new Map(defs.filter((d) => d.aggregatedKind === "struct").map((d) => [d.name, d]));
      this.bySchema.set(schema.id, { reader: new this.MessageReader(schema.name, defs), enums, structs });
    }
    return this.bySchema.get(schema.id);
  }
}

function plain(msg, types, type) {
  const out = {};
  const fields = types.structs.get(type).definitions.filter((f) => !f.isConstant && !f.name.endsWith("_dheader"));
  for (const f of fields.sort((a, b) => (a.name < b.name ? -1 : 1))) {
    const one = (x) => {
      if (f.isComplex) return plain(x, types, f.type);
      if (f.enumType) return types.enums.get(f.enumType).get(x);
      if (typeof x !== "bigint") return x;
      if (x >= 2n ** 53n || x <= -(2n ** 53n)) throw new Error(`${type}.${f.name}: ${x} is beyond 2^53`);
      return Number(x);
    };
    out[f.name] = f.isArray ? Array.from(msg[f.name], one) : one(msg[f.name]);
  }
  return out;
}

// `v` with the keys of every object in sorted order (cat's JSON is sorted).
export function sorted(v) {
  if (Array.isArray(v)) return v.map(sorted);
  if (v && typeof v === "object") return Object.fromEntries(Object.keys(v).sort().map((k) => [k, sorted(v[k])]));
  return v;
}

async function main() {
  const [npmDir, file, catFile] = process.argv.slice(2);
  const require = createRequire(path.join(path.resolve(npmDir), "package.json"));
  const { McapStreamReader } = require("@mcap/core");
  const fzstd = require("fzstd");
  const cat = readFileSync(catFile, "utf8").split("\n").filter((l) => l.length).map((l) => JSON.parse(l));
  const stream = new McapStreamReader({
    decompressHandlers: { zstd: (b, size) => fzstd.decompress(b, new Uint8Array(Number(size))) },
  });
  stream.append(readFileSync(file));
  const fox = new FoxgloveDecoder(require);
  const schemas = new Map(), channels = new Map(), decoded = {};
  let i = 0, failures = 0;
  const fail = (what) => { if (++failures < 20) console.error(`FAIL: ${file}: ${what}`); };
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    if (rec.type === "Channel") channels.set(rec.id, rec);
    if (rec.type !== "Message") continue;
    const ch = channels.get(rec.channelId), want = cat[i++];
    if (!want || want.topic !== ch.topic) { fail(`message ${i}: ${ch.topic}, cat printed ${want?.topic}`); continue; }
    let got;
    try {
      got = JSON.stringify(fox.decode(schemas.get(ch.schemaId), rec.data));
    } catch (e) {
      fail(`message ${i} (${ch.topic}): Foxglove's MessageReader: ${e.message}`);
      continue;
    }
    if (got !== JSON.stringify(sorted(want.sample))) fail(`message ${i} (${ch.topic}): Foxglove ${got}, cat ${JSON.stringify(want.sample)}`);
    else decoded[ch.topic] = (decoded[ch.topic] ?? 0) + 1;
  }
  if (i !== cat.length) fail(`${i} messages, cat printed ${cat.length}`);
  const n = Object.values(decoded).reduce((a, b) => a + b, 0);
  console.log(`${file}: Foxglove's MessageReader decoded ${n} of ${cat.length} messages to cat's samples: ${JSON.stringify(decoded)}`);
  if (failures || n !== cat.length || n === 0) process.exit(1);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) await main();
