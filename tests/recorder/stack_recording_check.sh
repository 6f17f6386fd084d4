#!/usr/bin/env bash
# ctest recorder_stack_check (docs/tools.md, "Verification"):
#   stack_recording_check.sh BUILD_DIR NPM_DIR WORK_DIR
# 1. The real stack (deploy/iac-stack run) records 3000 toy-room steps; while
#    it runs, `iac-tool top --once --json` sees it; the recorder misses nothing.
# 2. @mcap/core and @foxglove/cdr (npm) read the recording: every schema,
#    channel and message intact; Foxglove's reader (@foxglove/omgidl-parser
#    and -serialization) decodes every message to iac-tool cat's sample
#    (check_recording.mjs), and those of fuzz_seeds' recording, which holds
#    the playground's WorldSpec with its primitives (foxglove_decode.mjs).
# 3. `iac-tool export --runner-layout` gives byte for byte the trace.csv and
#    splits.csv of iac-run with the same config and seed.
# 3b. figures.py draws figures 4 and 5 (PNG and SVG) from the recording itself.
# 4. `iac-tool replay` of the world spec and the transitions into a fresh
#    predictor and assessor gives the same learning-progress sequence (and
#    prediction errors) as recorded.
# Exits 77 (ctest SKIP) only when node or npm is missing.
set -euo pipefail
BUILD=$1 NPM=$2 W=$3
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
# The stack's Foxglove bridge on a port of its own (tests run in parallel).
export IAC_BRIDGE_PORT=$("$ROOT/tests/free-port")
TOOL=$BUILD/services/iac-tool
XML=$ROOT/deploy/cyclonedds-loopback.xml
export CYCLONEDDS_URI=file://$XML IAC_BUILD_DIR=$BUILD
STEPS=3000
DOM=$((150 + $$ % 40))
FAILS=0
fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
pids=()
trap 'for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done' EXIT
rm -rf "$W"; mkdir -p "$W"

# ---- 1. the stack, recorded, and top while it runs
"$ROOT/deploy/iac-stack" run --out "$W/out" --domain "$DOM" --run-id reccheck --set steps=$STEPS --set seed=3 --no-dashboard --no-bridge \
  >"$W/run.log" 2>&1 &
run=$!; pids+=("$run")
for ((i = 0; i < 150; i++)); do
  grep -q 'state ready -> running' "$W/out/logs/world_bridge.log" 2>/dev/null && break
  sleep 0.1
done
"$TOOL" top --once --json --domain "$DOM" --window 1.5 >"$W/top.json" 2>"$W/top.err" || fail "top: $(cat "$W/top.err")"
wait "$run" || fail "the stack run failed: $(tail -20 "$W/run.log")"
REC=$W/out/reccheck.mcap
[[ -s "$REC" ]] || { echo "FAIL: no recording $REC"; exit 1; }
/usr/bin/python3 - "$W/top.json" <<'PY' || fail "top --once --json: $(cat "$W/top.json")"
import json, sys
j = json.loads(open(sys.argv[1]).read().splitlines()[-1])
roles = {s["role"] for s in j["services"]}
assert {"world_bridge", "predictor", "assessor", "selector", "recorder"} <= roles, roles
assert j["world"] == "toy_room" and j["label"] == "zone", j
assert j["regions"] >= 1 and isinstance(j["top_regions"], list)
PY
"$TOOL" info --json "$REC" >"$W/info.json" || fail "info"
/usr/bin/python3 - "$W/info.json" "$STEPS" <<'PY' || fail "info --json: $(head -c 2000 "$W/info.json")"
import json, sys
j, steps = json.load(open(sys.argv[1])), int(sys.argv[2])
# Nothing missed on the reliable topics; the heartbeats (iac/service_status)
# are best effort by design (docs/topics.md): a loss there is counted, not failed.
r = j["recorder"]
reliable_gaps = sum(int(v) for k, v in r.items() if k.startswith("gaps.") and k != "gaps.iac/service_status")
assert reliable_gaps == 0 and r["queue_dropped"] == "0" and r["dds_lost"] == "0", r
assert j["missed_samples"] == int(r["gaps.iac/service_status"]), r
if j["missed_samples"]:
    print(f"note: {j['missed_samples']} best-effort heartbeat(s) lost, counted")
counts = {t["topic"]: t["count"] for t in j["topics"]}
assert counts["iac/transition"] == steps and counts["iac/motor_command"] == steps, counts
assert counts["iac/prediction_error"] == steps, counts
PY
grep -q "^missed  .* samples (the recorder's count)" "$W/out/summary.txt" || fail "summary.txt: $(cat "$W/out/summary.txt")"
((FAILS)) || echo "ok: the stack recorded $STEPS steps, nothing missed on the reliable topics; top saw it"

# ---- 2. @mcap/core, @foxglove/cdr and Foxglove's omgidl reader
if command -v node >/dev/null && command -v npm >/dev/null; then
  mkdir -p "$NPM"
  installed() {
    local p
    for p in @mcap/core fzstd @foxglove/cdr @foxglove/omgidl-parser @foxglove/omgidl-serialization; do
      [[ -f "$NPM/node_modules/$p/package.json" ]] || return 1
    done
  }
  if ! installed; then
    (
      flock 9
      if ! installed; then
        [[ -f "$NPM/package.json" ]] || echo '{"name":"iac-mcap-check","private":true}' >"$NPM/package.json"
        npm install --prefix "$NPM" --no-audit --no-fund --loglevel=error '@mcap/core@^2' 'fzstd@^0.1' '@foxglove/cdr@^3' \
          '@foxglove/omgidl-parser@^1' '@foxglove/omgidl-serialization@^1'
      fi
    ) 9>"$NPM/.install.lock"
  fi
  "$TOOL" cat "$REC" >"$W/cat.jsonl" || fail "cat"
  node "$HERE/check_recording.mjs" "$NPM" "$REC" "$W/cat.jsonl" "$ROOT/idl/iac.idl" "$STEPS" || fail "@mcap/core check"
  # Both worlds' WorldSpec (only the playground's has primitives), in the
  # recording fuzz_seeds writes as the recorder does, decoded by Foxglove.
  if [[ -x $BUILD/tests/fuzz/fuzz_seeds ]]; then
    "$BUILD/tests/fuzz/fuzz_seeds" "$W/seeds" >"$W/seeds.log" 2>&1 || fail "fuzz_seeds: $(tail -3 "$W/seeds.log")"
    "$TOOL" cat "$W/seeds/mcap/recorder-zstd.mcap" >"$W/seeds-cat.jsonl" || fail "cat of the seed recording"
    grep -q '"world":"playground"' "$W/seeds-cat.jsonl" || fail "the seed recording has no playground WorldSpec"
    node "$HERE/foxglove_decode.mjs" "$NPM" "$W/seeds/mcap/recorder-zstd.mcap" "$W/seeds-cat.jsonl" ||
      fail "Foxglove's reader on the seed recording"
  else
    fail "no $BUILD/tests/fuzz/fuzz_seeds (build the fuzz_seeds target)"
  fi
  NODE=1
else
  echo "node or npm missing: the @mcap/core check is skipped"
  NODE=0
fi

# ---- 3. export --runner-layout against iac-run
"$TOOL" export "$REC" --runner-layout "$W/fromrec" >"$W/export.log" 2>&1 || fail "export: $(cat "$W/export.log")"
"$BUILD/services/runner/iac-run" --config "$W/out/experiment.json" --out "$W/ref" -q >"$W/iac-run.log" 2>&1 ||
  fail "iac-run: $(cat "$W/iac-run.log")"
for f in trace.csv splits.csv; do
  cmp "$W/fromrec/$f" "$W/ref/$f" || fail "$f from the recording differs from iac-run's: $(diff "$W/fromrec/$f" "$W/ref/$f" | head -5)"
done
echo "ok: export --runner-layout equals iac-run ($(wc -l <"$W/ref/trace.csv") trace lines, $(wc -l <"$W/ref/splits.csv") split lines)"

# ---- 3b. the paper's figures straight from the recording (figures.py exports it)
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  cp "$REC" "$W/figrec.mcap"
  /usr/bin/python3 "$ROOT/services/experiments/figures.py" all "$W/figrec.mcap" >"$W/figures.log" 2>&1 ||
    fail "figures.py from the recording: $(tail -5 "$W/figures.log")"
  for f in fig4_zone_shares fig5_region_errors; do
    for e in png svg; do
      [[ -s "$W/figrec-runner-layout/figures/$f.$e" ]] || fail "figures.py drew no $f.$e from the recording"
    done
  done
  cmp "$W/figrec-runner-layout/trace.csv" "$W/ref/trace.csv" || fail "figures.py's export of the recording differs from iac-run"
  echo "ok: figures 4 and 5 drawn from the recording"
else
  echo "skip: figures (no python3-matplotlib)"
fi

# ---- 4. replay into a fresh predictor and assessor
D2=$((DOM + 40))
A=(--config "$W/out/experiment.json" --domain "$D2" --run-id reccheck --dds-config "$XML"
   --stack predictor,assessor,recorder --linger 0.5)
# (The recorder takes every topic the predictor and the assessor write, so
# that their writers match and they report ready, which the replay waits for.)
"$BUILD/services/iac-recorder" "${A[@]}" --include 'iac/learning_progress' --include 'iac/prediction_error' \
  --include 'iac/region_split' --include 'iac/region_stats' --include 'iac/service_status' \
  --out "$W/replayed.mcap" >"$W/rec2.log" 2>&1 & pids+=($!); r2=$!
"$BUILD/services/iac-predictor" "${A[@]}" >"$W/pred2.log" 2>&1 & pids+=($!); p2=$!
"$BUILD/services/iac-assessor" "${A[@]}" >"$W/ass2.log" 2>&1 & pids+=($!); a2=$!
"$TOOL" replay "$REC" --domain "$D2" --include iac/world_spec --include iac/transition --as-fast-as-possible \
  --run-id reccheck --wait-for predictor,assessor --linger 1 >"$W/replay.log" 2>&1 || fail "replay: $(cat "$W/replay.log")"
for p in $p2 $a2 $r2; do
  for ((i = 0; i < 600 && $(kill -0 "$p" 2>/dev/null && echo 1 || echo 0); i++)); do sleep 0.1; done
  kill -0 "$p" 2>/dev/null && { fail "a replay service did not finish"; kill -TERM "$p"; }
  wait "$p" || fail "a replay service failed: $(tail -3 "$W"/pred2.log "$W"/ass2.log "$W"/rec2.log)"
done
"$TOOL" cat "$REC" --topic iac/learning_progress --topic iac/prediction_error >"$W/lp1.jsonl"
"$TOOL" cat "$W/replayed.mcap" --topic iac/learning_progress --topic iac/prediction_error >"$W/lp2.jsonl"
/usr/bin/python3 - "$W/lp1.jsonl" "$W/lp2.jsonl" "$STEPS" <<'PY' || fail "the replayed learning progress differs"
import json, sys
def load(p):
    by = {}
    for line in open(p):
        j = json.loads(line)
        by.setdefault(j["topic"], []).append(j["sample"])
    for k in by:
        by[k].sort(key=lambda s: (s["step"], s["region"]))
    return by
a, b, steps = load(sys.argv[1]), load(sys.argv[2]), int(sys.argv[3])
for topic in ("iac/learning_progress", "iac/prediction_error"):
    x, y = a.get(topic, []), b.get(topic, [])
    assert len(x) >= steps and len(x) == len(y), (topic, len(x), len(y))
    for i, (u, v) in enumerate(zip(x, y)):
        assert u == v, (topic, i, u, v)
print(f"ok: the replay gave the same {len(a['iac/learning_progress'])} learning-progress samples "
      f"and {len(a['iac/prediction_error'])} prediction errors")
PY
if ((FAILS)); then
  echo "$FAILS check(s) failed"
  exit 1
fi
((NODE)) || exit 77
echo "all checks passed"
