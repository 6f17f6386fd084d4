// iac-dashboard's page: polls /api/state?since=CURSOR every half second and
// merges what changed (docs/dashboard.md, "API"). window.dashboard holds the
// merged state, for the browser test.
"use strict";

const POLL_MS = 500;
const COLOURS = ["#dc2626", "#2563eb", "#16a34a", "#d97706", "#7c3aed", "#0891b2", "#db2777",
  "#65a30d", "#475569", "#ea580c"];
const colour = (i) => COLOURS[i % COLOURS.length];

const dash = {
  cursor: 0, polls: 0, world: "", step: null, shares: [], values: [], regions: new Map(),
  splits: [], map: null, services: [], drawnSplits: -1,
};
window.dashboard = dash;

function lineChart(id, yTitle) {
  return new Chart(document.getElementById(id), {
    type: "line",
    data: { datasets: [] },
    options: {
      animation: false, responsive: true, maintainAspectRatio: false, parsing: false,
      normalized: true, elements: { point: { radius: 0 }, line: { borderWidth: 1.5 } },
      scales: { x: { type: "linear", title: { display: true, text: "step" } },
                y: { title: { display: true, text: yTitle } } },
      plugins: { legend: { labels: { boxWidth: 12 } } },
    },
  });
}
const charts = { shares: lineChart("shares", "share"), errors: lineChart("errors", "mean error"),
  progress: lineChart("progress", "learning progress") };
dash.charts = charts;

// Replaces or extends `points` with a series of the API ({full, points}).
function merge(points, s) {
  if (s.full) points.length = 0;
  for (const p of s.points) points.push(p);
  return points;
}

function reset() {
  dash.shares = []; dash.regions = new Map(); dash.splits = []; dash.drawnSplits = -1;
  dash.drawnRegions = "";
}

function apply(j) {
  if (j.since === 0 && dash.cursor !== 0) reset();
  dash.cursor = j.cursor; dash.world = j.world; dash.step = j.step ?? j.last_transition;
  dash.values = j.shares.values;
  merge(dash.shares, j.shares);
  for (const [id, s] of Object.entries(j.regions)) {
    if (!dash.regions.has(id)) dash.regions.set(id, []);
    merge(dash.regions.get(id), s);
  }
  for (const s of j.splits) dash.splits.push(s);
  dash.map = j.map; dash.services = j.services; dash.dims = j.dims; dash.mode = j.mode;
  dash.polls += 1;
  drawHeader(j);
  drawShares(j.shares);
  drawRegions();
  if (dash.splits.length !== dash.drawnSplits) drawTree();
  drawMap();
  drawServices();
}

function drawHeader(j) {
  document.getElementById("world").textContent = j.world || "–";
  document.getElementById("step").textContent = dash.step ?? "–";
  document.getElementById("steps").textContent = j.steps || "∞";
  document.getElementById("regions").textContent = String(2 * dash.splits.length + 1);
  document.getElementById("split-count").textContent = String(dash.splits.length);
  document.getElementById("mode").textContent =
    j.mode === "recording" ? `recording ${j.recording}` : `live${j.run_id ? " run " + j.run_id : ""}`;
  document.getElementById("share-window").textContent = j.shares.window;
  document.getElementById("shares-title").textContent =
    j.shares.label ? `Time shares per ${j.shares.label}` : "Time shares (world not labelled here)";
}

function drawShares() {
  const c = charts.shares;
  c.data.datasets = dash.values.map((name, k) => ({
    label: name, borderColor: colour(k), backgroundColor: colour(k),
    data: dash.shares.map((p) => ({ x: p[0], y: p[1 + k] })),
  }));
  c.update("none");
}

// The curves of the SHOWN leaves with the highest latest learning progress
// (every region's curve is kept; a chart of hundreds would show nothing).
const SHOWN = 10;
function drawRegions() {
  const leaves = (dash.map?.leaves ?? []).filter((l) => dash.regions.has(String(l.region)));
  leaves.sort((a, b) => (b.progress ?? -Infinity) - (a.progress ?? -Infinity));
  const ids = leaves.slice(0, SHOWN).map((l) => String(l.region));
  const key = ids.join(",") + "|" + dash.cursor;
  if (key === dash.drawnRegions) return;
  dash.drawnRegions = key;
  for (const [chart, k] of [[charts.errors, 1], [charts.progress, 2]]) {
    chart.data.datasets = ids.map((id, i) => ({
      label: `R${id}`, borderColor: colour(i), backgroundColor: colour(i),
      data: dash.regions.get(id).map((p) => ({ x: p[0], y: p[k] })),
    }));
    chart.update("none");
  }
}

function svgEl(name, attrs, parent) {
  const e = document.createElementNS("http://www.w3.org/2000/svg", name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// The tree of the splits: leaves spread evenly in order, each cut above the
// middle of its children, one row per depth.
function layoutTree() {
  const byParent = new Map(dash.splits.map((s) => [s.parent, s]));
  const children = new Set(dash.splits.flatMap((s) => [s.left, s.right]));
  const root = dash.splits.map((s) => s.parent).find((p) => !children.has(p)) ?? 0;
  const nodes = [];
  let nextLeaf = 0, depthMax = 0;
  const walk = (id, depth) => {
    depthMax = Math.max(depthMax, depth);
    const s = byParent.get(id);
    if (!s) { nodes.push({ id, depth, x: nextLeaf++ }); return nodes[nodes.length - 1]; }
    const l = walk(s.left, depth + 1), r = walk(s.right, depth + 1);
    const n = { id, depth, x: (l.x + r.x) / 2, split: s, l, r };
    nodes.push(n);
    return n;
  };
  walk(root, 0);
  return { nodes, leaves: nextLeaf, depthMax };
}

function drawTree() {
  const box = document.getElementById("tree");
  box.textContent = "";
  const { nodes, leaves, depthMax } = layoutTree();
  // Fit the width (down to 3 px a leaf, then scroll) and about 640 px of height.
  const dx = Math.max(3, Math.min(70, (box.clientWidth - 40) / Math.max(1, leaves)));
  const dy = Math.max(14, Math.min(44, 640 / Math.max(1, depthMax)));
  const labels = dx >= 45;
  const svg = svgEl("svg", { width: 40 + leaves * dx, height: 40 + (depthMax + 1) * dy }, box);
  const pos = (n) => [20 + n.x * dx + dx / 2, 20 + n.depth * dy];
  for (const n of nodes) {
    if (!n.split) continue;
    const [x, y] = pos(n);
    for (const c of [n.l, n.r]) {
      const [cx, cy] = pos(c);
      svgEl("path", { class: "edge", d: `M${x},${y} L${cx},${cy}` }, svg);
    }
  }
  for (const n of nodes) {
    const [x, y] = pos(n);
    const s = n.split;
    const g = svgEl("g", s ? { class: "split", "data-region": n.id, "data-dim": s.dim,
      "data-cut": s.cut, "data-step": s.step } : { class: "leaf", "data-region": n.id }, svg);
    svgEl("circle", { cx: x, cy: y, r: s ? Math.min(5, 1 + dx / 3) : Math.min(3, 1 + dx / 4) }, g);
    const name = s ? (dash.dims?.[s.dim] ?? `d${s.dim}`) : "";
    svgEl("title", {}, g).textContent = s
      ? `region ${n.id}: ${name} < ${s.cut.toPrecision(4)} at step ${s.step} -> ${s.left}, ${s.right}`
      : `leaf region ${n.id}`;
    if (s && labels) {
      svgEl("text", { x: x + 7, y: y - 4 }, g).textContent = `${name}<${s.cut.toPrecision(3)}`;
      svgEl("text", { x: x + 7, y: y + 9, fill: "#666" }, g).textContent = `t=${s.step}`;
    }
  }
  dash.drawnSplits = dash.splits.length;
}

// Blue (negative) through white to red (highest) learning progress.
function progressColour(v, max) {
  if (v === null || max <= 0) return "#e5e7eb";
  const t = Math.max(-1, Math.min(1, v / max));
  const a = Math.round(255 * (1 - Math.abs(t)));
  return t >= 0 ? `rgb(255,${a},${a})` : `rgb(${a},${a},255)`;
}

function drawMap() {
  const cv = document.getElementById("map"), g = cv.getContext("2d");
  g.clearRect(0, 0, cv.width, cv.height);
  const m = dash.map;
  if (!m) return;
  const pad = 36, w = cv.width - 2 * pad, h = cv.height - 2 * pad;
  const sx = (v) => pad + (w * (v - m.x[0])) / (m.x[1] - m.x[0] || 1);
  const sy = (v) => cv.height - pad - (h * (v - m.y[0])) / (m.y[1] - m.y[0] || 1);
  const max = Math.max(1e-12, ...m.leaves.map((l) => Math.abs(l.progress ?? 0)));
  // Leaves cut on other dimensions overlap in this projection: half opaque.
  g.globalAlpha = 0.5;
  for (const l of m.leaves) {
    g.fillStyle = progressColour(l.progress, max);
    g.fillRect(sx(l.x[0]), sy(l.y[1]), sx(l.x[1]) - sx(l.x[0]), sy(l.y[0]) - sy(l.y[1]));
    g.strokeStyle = "#374151";
    g.strokeRect(sx(l.x[0]), sy(l.y[1]), sx(l.x[1]) - sx(l.x[0]), sy(l.y[0]) - sy(l.y[1]));
  }
  g.globalAlpha = 1;
  g.fillStyle = "#111"; g.font = "12px sans-serif";
  g.fillText(`${m.names[0]} (dim ${m.dims[0]})`, pad + w / 2 - 40, cv.height - 8);
  g.save(); g.translate(12, pad + h / 2 + 40); g.rotate(-Math.PI / 2);
  g.fillText(`${m.names[1]} (dim ${m.dims[1]})`, 0, 0); g.restore();
  document.getElementById("map-note").textContent =
    `${m.leaves.length} leaves in ${m.names[0]} × ${m.names[1]}, coloured by learning progress ` +
    "(red: highest, blue: negative).";
}

function drawServices() {
  const body = document.querySelector("#services tbody");
  body.textContent = "";
  for (const s of dash.services) {
    const tr = document.createElement("tr");
    if (!s.healthy) tr.className = "bad";
    tr.dataset.service = s.service;
    for (const v of [s.service, s.role, s.state, s.step, s.received, s.published, s.refused,
      s.foreign, s.missed, `${s.heartbeat_age_s.toFixed(1)} s`]) {
      const td = document.createElement("td");
      td.textContent = String(v);
      tr.appendChild(td);
    }
    if (s.message) tr.title = s.message;
    body.appendChild(tr);
  }
}

async function poll() {
  const conn = document.getElementById("conn");
  try {
    const r = await fetch(`api/state?since=${dash.cursor}`, { cache: "no-store" });
    if (!r.ok) throw new Error(`HTTP ${r.status}`);
    apply(await r.json());
    conn.textContent = dash.mode === "recording" ? "loaded" : "live"; conn.className = "ok";
  } catch (e) {
    conn.textContent = `no answer (${e.message})`; conn.className = "bad";
  }
  if (dash.mode !== "recording") setTimeout(poll, POLL_MS);
}
poll();
