// The Foxglove bridge seen as Foxglove sees it (ctest foxglove_bridge_stack).
//
//   node bridge_client.mjs live NPM_DIR URL OUT.json SECONDS
//     connects two clients to URL while the stack runs: one through
//     @foxglove/ws-protocol's FoxgloveClient (Foxglove's own client), which
//     subscribes to iac/world_spec, iac/transition and iac/learning_progress
//     (and to a channel that does not exist: a status error) and keeps every
//     message; and a slow one (the `ws` package) that subscribes to every
//     channel, stops reading, and a second later unsubscribes from
//     iac/region_stats. Writes what it got
//     to OUT.json once the bridge closes the connection (the run is over) or
//     after SECONDS.
//   node bridge_client.mjs compare NPM_DIR OUT.json REC.mcap CAT.jsonl TOPICS.md LAYOUT.json
//     checks OUT.json against the recording of the same run: every topic of
//     docs/topics.md advertised with encoding cdr, schemaEncoding omgidl and
//     the recording's own schema; every message the bytes the recording holds
//     for its step (and region), decoded by @foxglove/omgidl-serialization's
//     MessageReader with the advertised schema to what `iac-tool cat` prints;
//     the transitions' steps consecutive, each with its learning progress
//     (from the first one that has it);
//     and every message path of the Foxglove layout a channel the bridge
//     advertises, its filter and field members of the channel's type.
// Exit 1 on any failure, naming it.
import { createRequire } from "node:module";
import { readFileSync, writeFileSync } from "node:fs";
import path from "node:path";

import { FoxgloveDecoder, sorted } from "../recorder/foxglove_decode.mjs";

const LIVE_TOPICS = ["iac/world_spec", "iac/transition", "iac/learning_progress"];
const MIN_TRANSITIONS = 1000;

function requireFrom(npmDir) {
  return createRequire(path.join(path.resolve(npmDir), "package.json"));
}

// Opens a WebSocket to `url` with the Foxglove subprotocol, retrying while
// the bridge is not listening yet. `attach(ws)` runs before the connection
// opens, as Foxglove does it: the server's first messages come with the
// handshake.
async function connect(WebSocket, url, proto, deadline, attach) {
  for (;;) {
    const ws = new WebSocket(url, [proto]);
    ws.on("error", () => {});
    const ok = await new Promise((resolve) => {
      ws.once("open", () => resolve(true));
      ws.once("error", () => resolve(false));
      attach(ws);
    });
    if (ok) return ws;
    if (Date.now() > deadline) throw new Error(`cannot connect to ${url}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

// Subscribes to every channel, then stops reading its socket.
function slowClient(ws, out) {
  ws.on("message", (data, isBinary) => {
    if (isBinary) {
      out.slow.binary++;
      return;
    }
    const m = JSON.parse(data.toString());
    if (m.op !== "advertise" || out.slow.paused) return;
    const subscriptions = m.channels.map((c, i) => ({ id: i, channelId: c.id }));
    ws.send(JSON.stringify({ op: "subscribe", subscriptions }));
    out.slow.subscribed = subscriptions.length;
    out.slow.paused = true;
    ws.pause();
    // A second later it gives up iac/region_stats, which no one else reads:
    // the bridge then closes that reader.
    const stats = m.channels.findIndex((c) => c.topic === "iac/region_stats");
    setTimeout(() => ws.send(JSON.stringify({ op: "unsubscribe", subscriptionIds: [stats] })), 1000);
  });
}

// Foxglove's client on `ws`: keeps every message of LIVE_TOPICS; `closed`
// resolves once the connection is closed.
function foxgloveClient(FoxgloveClient, ws, out) {
  const client = new FoxgloveClient({ ws });
  out.errors = [];  // a failed attempt's, if any, are not the bridge's
  const topicOf = new Map();
  client.on("serverInfo", (m) => (out.serverInfo = m));
  client.on("status", (m) => out.statuses.push(m));
  client.on("error", (e) => out.errors.push(String(e)));
  client.on("advertise", (channels) => {
    out.channels.push(...channels);
    for (const c of channels) if (LIVE_TOPICS.includes(c.topic)) topicOf.set(client.subscribe(c.id), c.topic);
    client.subscribe(999);  // no such channel: a status error comes back
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
    out.messages.push({ topic: topicOf.get(subscriptionId), recv_ns: timestamp.toString(), hex: bytes.toString("hex") });
  });
  out.closed = new Promise((resolve) => client.on("close", resolve));
}

async function live(npmDir, url, outFile, seconds) {
  const require = requireFrom(npmDir);
  const WebSocket = require("ws");
  const { FoxgloveClient } = require("@foxglove/ws-protocol");
  const proto = FoxgloveClient.SUPPORTED_SUBPROTOCOL;
  const deadline = Date.now() + seconds * 1000;
  const out = { channels: [], messages: [], statuses: [], errors: [], slow: { binary: 0, paused: false } };
  // The slow client first, so that it is subscribed before the bulk of the run.
  const slow = await connect(WebSocket, url, proto, deadline, (ws) => slowClient(ws, out));
  await connect(WebSocket, url, proto, deadline, (ws) => foxgloveClient(FoxgloveClient, ws, out));
  const timeout = new Promise((r) => setTimeout(() => r("timeout"), Math.max(0, deadline - Date.now())));
  out.end = (await Promise.race([out.closed, timeout])) === "timeout" ? "timeout" : "closed by the bridge";
  slow.terminate();
  delete out.closed;
  writeFileSync(outFile, JSON.stringify(out));
  console.log(`live: ${out.channels.length} channels, ${out.messages.length} messages; ${out.end}; ` +
    `the slow client took ${out.slow.binary} messages of ${out.slow.subscribed} channels before it stopped reading`);
  process.exit(0);
}

// The recording's messages of LIVE_TOPICS by key, with cat's sample, and
// each topic's schema.
function readRecording(require, file, catFile) {
  const { McapStreamReader } = require("@mcap/core");
  const fzstd = require("fzstd");
  const cat = readFileSync(catFile, "utf8").split("\n").filter((l) => l.length).map((l) => JSON.parse(l));
  const stream = new McapStreamReader({
    decompressHandlers: { zstd: (b, size) => fzstd.decompress(b, new Uint8Array(Number(size))) },
  });
  stream.append(readFileSync(file));
  const schemas = new Map(), channels = new Map(), byKey = new Map(), schemaOf = new Map();
  let i = 0;
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    if (rec.type === "Channel") {
      channels.set(rec.id, rec);
      schemaOf.set(rec.topic, { channel: rec, schema: schemas.get(rec.schemaId) });
    }
    if (rec.type !== "Message") continue;
    const c = cat[i++];
    const topic = channels.get(rec.channelId).topic;
    if (c.topic !== topic) throw new Error(`message ${i}: the recording has ${topic}, cat ${c.topic}`);
    if (LIVE_TOPICS.includes(topic)) byKey.set(keyOf(topic, c.sample), { hex: Buffer.from(rec.data).toString("hex"), sample: c.sample });
  }
  return { byKey, schemaOf };
}

function keyOf(topic, sample) {
  return topic === "iac/learning_progress" ? `${topic}:${sample.step}:${sample.region}` : `${topic}:${sample.step}`;
}

// The topics of docs/topics.md's table.
function documentedTopics(file) {
  return [...readFileSync(file, "utf8").matchAll(/^\| `(iac\/[a-z_]+)` \|/gm)].map((m) => m[1]);
}

function checkChannels(out, topics, schemaOf, fail) {
  const ids = new Set();
  for (const c of out.channels) {
    if (ids.has(c.id)) fail(`channel id ${c.id} advertised twice`);
    ids.add(c.id);
  }
  for (const t of topics) {
    const c = out.channels.find((ch) => ch.topic === t);
    if (!c) { fail(`${t} (docs/topics.md) is not advertised`); continue; }
    if (c.encoding !== "cdr" || c.schemaEncoding !== "omgidl") fail(`${t}: encoding ${c.encoding}, schemaEncoding ${c.schemaEncoding}`);
    const rec = schemaOf.get(t);
    if (!rec) continue;  // a topic this run did not record (iac/region_handover with one predictor)
    if (c.schemaName !== rec.schema.name) fail(`${t}: schemaName ${c.schemaName}, the recording's ${rec.schema.name}`);
    if (c.schema !== Buffer.from(rec.schema.data).toString("utf8")) fail(`${t}: the schema differs from the recording's`);
  }
}

// Every live message against the recording; returns the transitions' and
// the progress' steps.
function checkMessages(require, out, byKey, fail) {
  const fox = new FoxgloveDecoder(require);
  const channel = new Map(out.channels.map((c) => [c.topic, c]));
  const steps = { "iac/world_spec": [], "iac/transition": [], "iac/learning_progress": [] };
  for (const m of out.messages) {
    const c = channel.get(m.topic);
    const bytes = Buffer.from(m.hex, "hex");
    const decoded = fox.decode({ id: c.id, name: c.schemaName, data: Buffer.from(c.schema) }, bytes);
    const key = keyOf(m.topic, decoded);
    const rec = byKey.get(key);
    steps[m.topic].push(decoded.step);
    if (!rec) { fail(`${key}: not in the recording`); continue; }
    if (rec.hex !== m.hex) fail(`${key}: the bridge's bytes differ from the recording's`);
    const want = JSON.stringify(sorted(rec.sample)), got = JSON.stringify(sorted(decoded));
    if (want !== got) fail(`${key}: decoded ${got.slice(0, 300)}, cat has ${want.slice(0, 300)}`);
  }
  return steps;
}

function checkSteps(steps, fail) {
  const t = steps["iac/transition"];
  if (t.length < MIN_TRANSITIONS) fail(`only ${t.length} transitions came live (want at least ${MIN_TRANSITIONS})`);
  for (let i = 1; i < t.length; i++) {
    if (t[i] !== t[i - 1] + 1) { fail(`transition steps not consecutive: ${t[i - 1]} then ${t[i]}`); break; }
  }
  // The bridge opens its readers of both topics when the client subscribes,
  // which the writers match a moment apart: from the first step with both on,
  // every step has its progress.
  const progress = new Set(steps["iac/learning_progress"]);
  const from = t.findIndex((s) => progress.has(s));
  if (from < 0 || from > 100) fail(`the learning progress of the transitions' steps begins at index ${from}`);
  const missing = t.slice(Math.max(from, 0), -1).filter((s) => !progress.has(s));
  if (missing.length) fail(`${missing.length} transition steps without their learning progress, e.g. ${missing[0]}`);
  if (steps["iac/world_spec"].length !== 1) fail(`${steps["iac/world_spec"].length} world specs, want 1 (latched)`);
  return t.length ? `steps ${t[0]}..${t[t.length - 1]}` : "no step";
}

// Every message path a panel of the layout names (Plot paths, RawMessages
// topicPath), taken apart: [panel, topic, the fields its filter and its
// path name]. Message path syntax: TOPIC{field==value}.field
function layoutPaths(layout) {
  const out = [];
  const parse = (p) => {
    const m = p.match(/^([A-Za-z0-9_/]+)(?:\{([A-Za-z0-9_]+)==[^}]*\})?(?:\.([A-Za-z0-9_]+))?$/);
    return m ? [m[1], [m[2], m[3]].filter(Boolean)] : [p, ["(not a message path this check reads)"]];
  };
  for (const [id, cfg] of Object.entries(layout.configById)) {
    for (const p of cfg.paths ?? []) out.push([id, ...parse(p.value)]);
    if (cfg.topicPath) out.push([id, ...parse(cfg.topicPath)]);
  }
  return out;
}

// The member names of each channel's type, from its advertised schema.
function fieldsOf(require, channels) {
  const { parseIDL } = require("@foxglove/omgidl-parser");
  const out = new Map();
  for (const c of channels) {
    const def = parseIDL(c.schema).find((d) => d.name === c.schemaName);
    out.set(c.topic, new Set(def.definitions.filter((f) => !f.isConstant).map((f) => f.name)));
  }
  return out;
}

// The layout's shape (Foxglove's layout JSON: configById, the mosaic tree
// `layout` of panel ids) and its topics.
function checkLayout(require, file, out, fail) {
  const layout = JSON.parse(readFileSync(file, "utf8"));
  if (typeof layout.configById !== "object" || !layout.layout) { fail(`${file}: no configById or layout`); return 0; }
  const leaves = [];
  const walk = (n) => (typeof n === "string" ? leaves.push(n) : (walk(n.first), walk(n.second)));
  walk(layout.layout);
  for (const id of leaves) if (!layout.configById[id]) fail(`${file}: panel ${id} of the layout has no config`);
  // Panel ids are TYPE!suffix, of Foxglove's panel types; a Plot's paths are {value} items.
  for (const [id, cfg] of Object.entries(layout.configById)) {
    if (!/^(Plot|RawMessages|StateTransitions|Table)![A-Za-z0-9_]+$/.test(id)) fail(`${file}: panel id ${id}`);
    if (id.startsWith("Plot!") && !(cfg.paths?.length && cfg.paths.every((p) => typeof p.value === "string"))) fail(`${file}: ${id} has no paths`);
    if (id.startsWith("RawMessages!") && typeof cfg.topicPath !== "string") fail(`${file}: ${id} has no topicPath`);
  }
  const fields = fieldsOf(require, out.channels);
  const named = layoutPaths(layout);
  for (const [id, topic, names] of named) {
    if (!fields.has(topic)) { fail(`${file}: panel ${id} names ${topic}, not a channel of the bridge`); continue; }
    for (const f of names) if (!fields.get(topic).has(f)) fail(`${file}: panel ${id}: ${topic} has no field ${f}`);
  }
  if (!named.length) fail(`${file}: no panel names a topic`);
  return leaves.length;
}

function compare(npmDir, outFile, rec, catFile, topicsMd, layoutFile) {
  const require = requireFrom(npmDir);
  const out = JSON.parse(readFileSync(outFile, "utf8"));
  let failures = 0;
  const fail = (what) => { if (++failures < 20) console.error(`FAIL: ${what}`); };
  if (out.end !== "closed by the bridge") fail(`the live client ended by ${out.end}`);
  if (out.errors.length) fail(`client errors: ${out.errors.slice(0, 3)}`);
  const info = out.serverInfo ?? {};
  if (info.name !== "iac-foxglove-bridge" || info.metadata?.run_id !== "foxcheck" || info.capabilities?.length !== 0) {
    fail(`serverInfo ${JSON.stringify(info)}`);
  }
  const refusal = out.statuses.find((m) => m.level === 2 && /no channel 999/.test(m.message));
  if (!refusal || out.statuses.length !== 1) fail(`statuses ${JSON.stringify(out.statuses)}: want one error for channel 999`);
  const { byKey, schemaOf } = readRecording(require, rec, catFile);
  const topics = documentedTopics(topicsMd);
  if (topics.length < 10) fail(`only ${topics.length} topics read from ${topicsMd}`);
  checkChannels(out, topics, schemaOf, fail);
  const range = checkSteps(checkMessages(require, out, byKey, fail), fail);
  const panels = checkLayout(require, layoutFile, out, fail);
  if (failures) process.exit(1);
  console.log(`ok: ${out.channels.length} channels (every topic of docs/topics.md, cdr/omgidl, the recording's schemas); ` +
    `${out.messages.length} live messages (${range}) byte for byte the recording's and decoded as iac-tool cat; ` +
    `the layout's ${panels} panels name advertised channels and their fields only`);
}

const [mode, ...args] = process.argv.slice(2);
if (mode === "live") await live(args[0], args[1], args[2], Number(args[3]));
else if (mode === "compare") compare(...args);
else { console.error("usage: bridge_client.mjs live|compare ..."); process.exit(2); }
