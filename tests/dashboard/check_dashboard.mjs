// Drives iac-dashboard's page in headless Chromium (puppeteer-core) for
// tests/dashboard/dashboard_browser_test.sh:
//   node check_dashboard.mjs NPM_DIR live URL TOOL DOMAIN RUN_ID STEPS [SCREENSHOT]
//     the charts exist and grow with live data, the page's step follows
//     `iac-tool status`, the tree has as many cuts as the page was sent; waits
//     for the last step and writes the page's tree to stdout as JSON lines
//   node check_dashboard.mjs NPM_DIR recording URL
//     the page of a recording: writes its tree and its shares as JSON
// Either way the console must show no error, and no request may fail.
import { createRequire } from "node:module";
import { execFileSync } from "node:child_process";

const [npm, mode, url, ...rest] = process.argv.slice(2);
const require = createRequire(`${npm}/node_modules/`);
const puppeteer = require("puppeteer-core");

const problems = [];
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const fail = (what) => { console.error(`FAIL: ${what}`); process.exitCode = 1; };

// Waits until the server answers (the stack may still be coming up).
async function serverUp() {
  for (let i = 0; i < 300; i++) {
    try {
      if ((await fetch(`${url}api/state`)).ok) return;
    } catch { /* not listening yet */ }
    await sleep(100);
  }
  throw new Error(`no answer from ${url} in 30 s`);
}

async function openPage(browser) {
  await serverUp();
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1500 });
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("requestfailed", (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on("response", (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.dashboard && window.dashboard.polls > 0, { timeout: 10000 });
  return page;
}

// What the page shows: points of each chart, the step, the tree's cuts.
const snapshot = (page) => page.evaluate(() => {
  const d = window.dashboard;
  const newest = (c) => Math.max(-1, ...c.data.datasets.flatMap((s) => s.data.map((p) => p.x)));
  return {
    step: Number(document.getElementById("step").textContent),
    shares: d.charts.shares.data.datasets.map((s) => s.data.map((p) => [p.x, p.y])),
    sharePoints: d.charts.shares.data.datasets[0]?.data.length ?? 0,
    errorsNewest: newest(d.charts.errors), progressNewest: newest(d.charts.progress),
    splitsSent: d.splits.length, services: d.services.map((s) => s.service),
    mapLeaves: d.map ? d.map.leaves.length : 0,
    tree: [...document.querySelectorAll("#tree svg g.split")].map((g) => ({
      region: Number(g.dataset.region), dim: Number(g.dataset.dim),
      cut: Number(g.dataset.cut), step: Number(g.dataset.step) })),
    canvases: [...document.querySelectorAll("canvas")].map((c) => c.id),
  };
});

// The world bridge's step as `iac-tool status` reports it.
function toolStep(tool, domain, runId) {
  const out = execFileSync(tool, ["status", "--domain", domain, "--run-id", runId, "--service",
    "world_bridge", "--listen", "1"], { encoding: "utf8" });
  const row = out.split("\n").find((l) => l.startsWith("world_bridge"));
  return row ? Number(row.trim().split(/\s+/)[3]) : NaN;
}

async function live(page, [tool, domain, runId, steps, shot]) {
  // From the first share point on (the run has begun).
  await page.waitForFunction(() => window.dashboard.shares.length > 0, { timeout: 30000, polling: 100 });
  const a = await snapshot(page);
  for (const id of ["shares", "errors", "progress", "map"])
    if (!a.canvases.includes(id)) fail(`no canvas #${id}`);
  await sleep(3000);
  const b = await snapshot(page);
  const t0 = toolStep(tool, domain, runId);
  const c = await snapshot(page);
  console.log(`live: share points ${a.sharePoints} -> ${b.sharePoints}, newest error point ` +
    `${a.errorsNewest} -> ${b.errorsNewest}, page step ${c.step}, iac-tool status step ${t0}`);
  if (!(b.sharePoints > a.sharePoints)) fail(`the shares chart did not grow: ${a.sharePoints} -> ${b.sharePoints}`);
  for (const k of ["errorsNewest", "progressNewest"])
    if (!(b[k] > a[k])) fail(`the region curves did not advance (${k}): ${a[k]} -> ${b[k]}`);
  if (!(b.step > a.step)) fail(`the step did not advance: ${a.step} -> ${b.step}`);
  // The page polls every 0.5 s and status listens 1 s; a sanitizer build
  // is slow: within 5 s of steps.
  const rate = (b.step - a.step) / 3;
  if (!(Math.abs(c.step - t0) <= Math.max(200, 5 * rate))) fail(`page step ${c.step} vs iac-tool status ${t0} (rate ${rate.toFixed(0)}/s)`);
  if (c.tree.length !== c.splitsSent) fail(`the tree draws ${c.tree.length} cuts of the ${c.splitsSent} sent`);
  for (const s of ["world_bridge", "predictor", "assessor", "selector", "recorder"])
    if (!c.services.includes(s)) fail(`no health row for ${s}: ${c.services}`);
  if (shot) await page.screenshot({ path: shot, fullPage: true });
  await page.waitForFunction((n) => Number(document.getElementById("step").textContent) >= n - 1,
    { timeout: 60000, polling: 250 }, Number(steps));
  await sleep(1500);  // the last splits and progress
  return snapshot(page);
}

const browser = await puppeteer.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--no-sandbox", "--headless=new", "--disable-gpu", "--disable-dev-shm-usage"],
});
try {
  const page = await openPage(browser);
  const end = mode === "live" ? await live(page, rest) : (await sleep(500), await snapshot(page));
  if (end.mapLeaves !== end.tree.length + 1) fail(`the map has ${end.mapLeaves} leaves for ${end.tree.length} cuts`);
  console.log(JSON.stringify({ tree: end.tree, shares: end.shares, step: end.step }));
} finally {
  await browser.close();
}
for (const p of problems) fail(p);
