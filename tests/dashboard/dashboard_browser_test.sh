#!/usr/bin/env bash
# ctest dashboard_browser (docs/dashboard.md, "Tests"):
#   dashboard_browser_test.sh BUILD_DIR NPM_DIR WORK_DIR
# 1. A real lockstep stack (deploy/iac-stack up, own DDS domain, the dashboard
#    on a port of its own) runs STEPS toy-room steps. Headless Chromium
#    (puppeteer-core) loads the page while it runs: the charts exist and
#    grow, the page's step follows `iac-tool status`, every service has a
#    health row; at the last step the page's split tree equals splits.csv of
#    `iac-tool export --runner-layout` of the recording, cut for cut.
# 2. iac-dashboard --recording on that recording: the page's tree equals
#    splits.csv again, and its shares curve equals the zone shares of
#    trace.csv in windows of 250 steps (analysis::WindowShares' rule).
# STEPS (30000, IAC_DASHBOARD_TEST_STEPS) is long enough for the browser to
# see the run go on (about 12 s here; longer under ASan, which only widens
# the window).
# Neither page may log a console error or fail a request.
# IAC_DASHBOARD_SCREENSHOT=PNG also saves the live page mid-run.
# Exits 77 (ctest SKIP) only when chromium, node or npm is missing.
set -euo pipefail
BUILD=$1 NPM=$2 W=$3
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
TOOL=$BUILD/services/iac-tool
export CYCLONEDDS_URI=file://$ROOT/deploy/cyclonedds-loopback.xml IAC_BUILD_DIR=$BUILD
STEPS=${IAC_DASHBOARD_TEST_STEPS:-30000}
for x in /usr/bin/chromium node npm; do
  command -v "$x" >/dev/null || { echo "SKIP: $x is missing"; exit 77; }
done
# A domain of its own in [100, 230), claimed with the lock files of
# tests/integration/stack.cc's TestDomain(), held until this script ends;
# the dashboard's ports follow from it.
DOM=""
for i in $(seq 0 129); do
  d=$((100 + ($$ + i) % 130))
  exec {lock}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
  if flock -n "$lock"; then DOM=$d; break; fi
  exec {lock}>&-
done
[[ -n "$DOM" ]] || { echo "FAIL: no free DDS domain in [100, 230)"; exit 1; }
PORT=$((20000 + DOM)) PORT2=$((20300 + DOM))
FAILS=0
fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
dash=""
cleanup() {
  "$ROOT/deploy/iac-stack" down --out "$W/out" --grace 3 >/dev/null 2>&1 || true
  [[ -z "$dash" ]] || kill -TERM "$dash" 2>/dev/null || true
}
trap cleanup EXIT
rm -rf "$W"; mkdir -p "$W" "$NPM"

installed() { [[ -f "$NPM/node_modules/puppeteer-core/package.json" ]]; }
if ! installed; then
  (
    flock 9
    if ! installed; then
      [[ -f "$NPM/package.json" ]] || echo '{"name":"iac-test-npm","private":true}' >"$NPM/package.json"
      PUPPETEER_SKIP_DOWNLOAD=1 npm install --prefix "$NPM" --no-audit --no-fund --loglevel=error 'puppeteer-core@^24'
    fi
  ) 9>"$NPM/.install.lock"
fi

# ---- 1. live
# The browser starts while the stack comes up and opens the page as soon as
# the dashboard (started before the roles) answers.
"$ROOT/deploy/iac-stack" up --out "$W/out" --domain "$DOM" --run-id dash --set steps="$STEPS" \
  --set seed=4 --dashboard-port "$PORT" --no-bridge >"$W/up.log" 2>&1 &
up=$!
node "$HERE/check_dashboard.mjs" "$NPM" live "http://127.0.0.1:$PORT/" "$TOOL" "$DOM" dash "$STEPS" \
  "${IAC_DASHBOARD_SCREENSHOT:-}" >"$W/live.json" 2>"$W/live.err" || fail "the live page: $(cat "$W/live.err")"
wait "$up" || { cat "$W/up.log"; exit 1; }
head -n 1 "$W/live.json"
# The recorder ends once every role is done; the dashboard stays until down.
for _ in $(seq 1 300); do [[ -s "$W/out/rc/recorder" ]] && break; sleep 0.1; done
"$ROOT/deploy/iac-stack" down --out "$W/out" --grace 3 >"$W/down.log" 2>&1 || fail "down: $(cat "$W/down.log")"
[[ "$(cat "$W/out/rc/dashboard" 2>/dev/null)" == 0 ]] || fail "the dashboard ended with '$(cat "$W/out/rc/dashboard" 2>/dev/null)', not 0"
REC=$W/out/dash.mcap
"$TOOL" export "$REC" --runner-layout "$W/export" >/dev/null || fail "export --runner-layout"

# ---- 2. the recording
"$BUILD/services/iac-dashboard" --recording "$REC" --port "$PORT2" >"$W/rec.log" 2>&1 &
dash=$!
for _ in $(seq 1 100); do grep -q "serving" "$W/rec.log" && break; sleep 0.1; done
node "$HERE/check_dashboard.mjs" "$NPM" recording "http://127.0.0.1:$PORT2/" >"$W/rec.json" \
  2>"$W/rec.err" || fail "the recording's page: $(cat "$W/rec.err")"
kill -TERM "$dash"; wait "$dash" || fail "iac-dashboard --recording ended with $? after SIGTERM"
dash=""

/usr/bin/python3 - "$W/export" "$W/live.json" "$W/rec.json" "$STEPS" <<'PY' || fail "the pages against the recording"
import csv, json, sys
exp, live, rec, steps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
splits = sorted((int(r["parent"]), int(r["dim"]), float(r["cut"]), int(r["step"]))
                for r in csv.DictReader(open(f"{exp}/splits.csv")))
assert splits, "the run made no split: nothing to compare"
for name, f in (("live", live), ("recording", rec)):
    page = json.loads(open(f).read().splitlines()[-1])
    tree = sorted((t["region"], t["dim"], t["cut"], t["step"]) for t in page["tree"])
    assert tree == splits, f"{name}: the page's tree ({len(tree)} cuts) differs from splits.csv ({len(splits)})"
    print(f"ok: the {name} page's tree equals splits.csv, {len(splits)} cuts")
zones = [int(r["zone"]) for r in csv.DictReader(open(f"{exp}/trace.csv"))]
assert len(zones) == steps, len(zones)
want = [[sum(1 for z in zones[b:b + 250] if z == v) / 250 for v in range(3)] for b in range(0, steps, 250)]
got = json.loads(open(rec).read().splitlines()[-1])["shares"]
assert len(got) == 3 and all(len(s) == len(want) for s in got), (len(got), [len(s) for s in got], len(want))
for v in range(3):
    for w, (x, y) in enumerate(got[v]):
        assert x == w * 250 + 249 and abs(y - want[w][v]) < 1e-12, (v, w, x, y, want[w][v])
print(f"ok: the recording's shares equal trace.csv's zone shares, {len(want)} windows")
PY
((FAILS == 0)) || exit 1
echo "ok: dashboard live and from the recording"
