#!/usr/bin/env bash
# ctest tool_live_edit (docs/tools.md, "Verification"): iac-tool list, hz,
# filter and merge on a real stack run and its recording.
#   tool_live_edit_test.sh BUILD_DIR NPM_DIR WORK_DIR
# 1. deploy/iac-stack run (lockstep toy room, STEPS steps) on a domain of its
#    own; while it runs, `list` shows every topic with its type, the world
#    bridge as the tagged writer of iac/transition and the predictor among
#    its readers; `hz iac/transition` reports two windows whose sample counts
#    and rates equal those computed from the recording's publish times over
#    the same windows. On an empty domain both exit 1, saying so.
# 2. filter by step range: doctor healthy, and `export` of it equals the rows
#    of the full export in that range, topic by topic; by topic.
# 3. merge of two time halves equals the whole (`cat` byte for byte); merge
#    of two step halves has every message, the same at each log time.
# 4. @mcap/core reads a filter's and a merge's output (indexed and streamed,
#    CRCs checked) as cat does.
# 5. The exit codes: 2 for usage errors, 1 for a corrupt input, 0 (with a
#    warning) for one cut short.
# Exits 77 (ctest SKIP) only when node or npm is missing (after 1-3 and 5).
set -euo pipefail
BUILD=$1 NPM=$2 W=$3
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
TOOL=$BUILD/services/iac-tool
export CYCLONEDDS_URI=file://$ROOT/deploy/cyclonedds-loopback.xml IAC_BUILD_DIR=$BUILD
# Fewer steps in a sanitizer build (ASan at -O1: every tool some three times
# slower); its stack runs at some 4,000 steps/s, so 10,000 steps still
# outlast list and hz's two windows (5,000 did not: the second was empty).
STEPS=15000
grep -q '^IAC_SANITIZE:STRING=.' "$BUILD/CMakeCache.txt" 2>/dev/null && STEPS=10000
STEPS=${IAC_TEST_STEPS:-$STEPS}
FAILS=0
fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
pids=()
trap 'for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done' EXIT
rm -rf "$W"; mkdir -p "$W"

# Two DDS domains of this test's own (the stack's and an empty one), each
# held with a lock on /tmp/iac-test-domain-N as TestDomain() does
# (tests/integration/stack.cc).
claim_domain() {  # VAR SALT: sets VAR, keeps the lock's descriptor open
  local i d fd h=$(($$ * 7919 + $2))
  for ((i = 0; i < 130; i++)); do
    d=$((100 + (h + i) % 130))
    exec {fd}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
    if flock -n "$fd"; then
      printf -v "$1" %s "$d"
      return 0
    fi
    exec {fd}>&-
  done
  echo "FAIL: no free DDS domain in [100, 230)"
  exit 1
}
claim_domain DOM 0
claim_domain EMPTY 1

# ---- 1. list and hz while the stack runs
"$ROOT/deploy/iac-stack" run --out "$W/out" --domain "$DOM" --run-id toolcheck --set steps="$STEPS" \
  --set seed=5 --no-dashboard --no-bridge >"$W/run.log" 2>&1 &
run=$!; pids+=("$run")
for ((i = 0; i < 300; i++)); do
  grep -q 'state ready -> running' "$W/out/logs/world_bridge.log" 2>/dev/null && break
  sleep 0.1
done
# All three at once, while the run goes on (1.3 s at most; the run lasts longer).
"$TOOL" hz iac/transition --domain "$DOM" --window 0.5 --count 2 --json >"$W/hz.jsonl" 2>"$W/hz.err" &
hz=$!
"$TOOL" list --domain "$DOM" --json >"$W/list.json" 2>"$W/list.err" &
list=$!
"$TOOL" list --domain "$DOM" >"$W/list.txt" 2>&1 &
list_text=$!
wait $hz || fail "hz: $(cat "$W/hz.err")"
wait $list || fail "list: $(cat "$W/list.err")"
wait $list_text || fail "list (text): $(cat "$W/list.txt")"
wait "$run" || fail "the stack run failed: $(tail -20 "$W/run.log")"
REC=$W/out/toolcheck.mcap
[[ -s "$REC" ]] || { echo "FAIL: no recording $REC"; exit 1; }
/usr/bin/python3 - "$W/list.json" "$W/list.txt" <<'PY' || fail "list: $(head -c 3000 "$W/list.json")"
import json, sys
j = json.load(open(sys.argv[1]))
t = {x["topic"]: x for x in j["topics"]}
want = {"iac/world_spec": "WorldSpec", "iac/transition": "Transition", "iac/motor_command": "MotorCommand",
        "iac/sensor_state": "SensorState", "iac/prediction_error": "PredictionError",
        "iac/learning_progress": "LearningProgress", "iac/region_split": "RegionSplit",
        "iac/service_status": "ServiceStatus"}
for topic, ty in want.items():
    assert topic in t, (topic, sorted(t))
    assert t[topic]["types"] == ["iac_msgs::" + ty], t[topic]
w = t["iac/transition"]["writers"]
assert [(e.get("role"), e.get("name"), e.get("run")) for e in w] == [("world_bridge", "world_bridge", "toolcheck")], w
assert len(w[0]["participant"]) == 24 and w[0]["guid"].startswith(w[0]["participant"]), w
readers = {(e.get("role"), e.get("run")) for e in t["iac/transition"]["readers"]}
assert ("predictor", "toolcheck") in readers and ("recorder", "toolcheck") in readers, readers
roles = {e.get("role") for e in t["iac/service_status"]["writers"]}
assert {"world_bridge", "predictor", "assessor", "selector", "recorder"} <= roles, roles
text = open(sys.argv[2]).read()
assert "iac/transition  [iac_msgs::Transition]  1 writer, " in text, text
assert "  writer  world_bridge (world_bridge) run toolcheck  participant " in text, text
PY
"$TOOL" cat "$REC" >"$W/rec.jsonl"
grep '"topic":"iac/transition"' "$W/rec.jsonl" >"$W/transitions.jsonl"
/usr/bin/python3 - "$W/hz.jsonl" "$W/transitions.jsonl" <<'PY' || fail "hz against the recording: $(cat "$W/hz.jsonl")"
import json, re, sys
reports = [json.loads(l) for l in open(sys.argv[1])]
assert len(reports) == 2, reports
pub = sorted(int(re.search(r'"source_ns":(\d+)', l).group(1)) for l in open(sys.argv[2]))
for r in reports:
    assert r["topic"] == "iac/transition" and r["writers"] == 1, r
    assert r["samples"] >= 100, f"the run was not going through the window: {r}"
    inside = [t for t in pub if r["first_ns"] <= t <= r["last_ns"]]
    rate = (len(inside) - 1) / ((inside[-1] - inside[0]) / 1e9)
    # Best effort over loopback: every sample, unless the machine drops one.
    assert abs(len(inside) - r["samples"]) <= 0.01 * len(inside), (len(inside), r)
    assert abs(rate - r["rate_hz"]) <= 0.01 * rate, (rate, r)
    assert r["min_s"] <= r["mean_s"] <= r["max_s"] and r["std_s"] >= 0, r
    print(f"ok: hz {r['rate_hz']:.1f} Hz over {r['samples']} samples; the recording {rate:.1f} Hz "
          f"over {len(inside)} in the same window")
PY
rc=0; "$TOOL" hz iac/transition --domain "$EMPTY" --wait 0.5 2>"$W/hz-empty.err" || rc=$?
[[ $rc -eq 1 ]] && grep -q "no writer of iac/transition seen on domain $EMPTY" "$W/hz-empty.err" ||
  fail "hz on an empty domain: exit $rc, $(cat "$W/hz-empty.err")"
rc=0; "$TOOL" list --domain "$EMPTY" --window 0.3 2>"$W/list-empty.err" || rc=$?
[[ $rc -eq 1 ]] && grep -q "no writer or reader seen on domain $EMPTY" "$W/list-empty.err" ||
  fail "list on an empty domain: exit $rc, $(cat "$W/list-empty.err")"

# ---- 2. filter: a step range against the full export; one topic
A=1000 B=1999
"$TOOL" filter "$REC" -o "$W/steps.mcap" --start-step $A --end-step $B >"$W/filter.log" 2>&1 ||
  fail "filter: $(cat "$W/filter.log")"
"$TOOL" doctor "$W/steps.mcap" >"$W/doctor-steps.txt" || fail "doctor of the filtered file: $(cat "$W/doctor-steps.txt")"
"$TOOL" export "$REC" --out "$W/full" >/dev/null
"$TOOL" export "$W/steps.mcap" --out "$W/part" >/dev/null
/usr/bin/python3 - "$W/full" "$W/part" $A $B <<'PY' || fail "the filtered export"
import csv, os, sys
full, part, a, b = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
for name in ("iac_transition.csv", "iac_motor_command.csv", "iac_sensor_state.csv", "iac_prediction_error.csv",
             "iac_learning_progress.csv", "iac_region_stats.csv", "iac_service_status.csv"):
    rows = list(csv.reader(open(os.path.join(full, name))))
    step = rows[0].index("step")
    want = [r for r in rows[1:] if a <= int(r[step]) <= b]
    got = list(csv.reader(open(os.path.join(part, name))))
    assert got[0] == rows[0], (name, got[0], rows[0])
    assert got[1:] == want, (name, len(got) - 1, len(want))
    assert want, name
print(f"ok: filter --start-step {a} --end-step {b} exports exactly the full export's rows of those steps")
PY
"$TOOL" info --json "$W/steps.mcap" >"$W/steps-info.json"
/usr/bin/python3 -c "
import json, sys
j = json.load(open('$W/steps-info.json'))
c = {t['topic']: t['count'] for t in j['topics']}
assert c['iac/transition'] == $B - $A + 1 and c['iac/world_spec'] == 0 and len(c) == 11, c
" || fail "info of the filtered file: $(head -c 1500 "$W/steps-info.json")"
"$TOOL" filter "$REC" -o "$W/one.mcap" --topic iac/transition --topic iac/world_spec >/dev/null
"$TOOL" cat "$W/one.mcap" >"$W/one.jsonl"
cmp -s "$W/one.jsonl" <(grep -E '"topic":"iac/(transition|world_spec)"' "$W/rec.jsonl") ||
  fail "filter --topic: cat differs from cat --topic of the whole"
# --with-world-spec: the range keeps the world spec, so the runner layout
# can be exported from it: the full trace's rows of those steps.
"$TOOL" filter "$REC" -o "$W/steps-spec.mcap" --start-step $A --end-step $B --with-world-spec >/dev/null
"$TOOL" export "$REC" --runner-layout "$W/full-layout" >/dev/null
"$TOOL" export "$W/steps-spec.mcap" --runner-layout "$W/part-layout" >/dev/null ||
  fail "export --runner-layout of the range with its world spec"
/usr/bin/python3 - "$W/full-layout/trace.csv" "$W/part-layout/trace.csv" $A $B <<'PY' || fail "the range's trace.csv"
import sys
full, part = open(sys.argv[1]).read().splitlines(), open(sys.argv[2]).read().splitlines()
a, b = int(sys.argv[3]), int(sys.argv[4])
want = [full[0]] + [l for l in full[1:] if a <= int(l.split(",")[0]) <= b]
assert len(want) == b - a + 2 and part == want, (len(part), len(want), part[:2], want[:2])
PY

# ---- 3. merge: time halves give back the whole; step halves every message
"$TOOL" info --json "$REC" >"$W/info.json"
read -r T0 T1 < <(/usr/bin/python3 -c "import json; j = json.load(open('$W/info.json')); print(j['start_ns'], j['end_ns'])")
MID=$(((T0 + T1) / 2))
"$TOOL" filter "$REC" -o "$W/h1.mcap" --end-time $MID >/dev/null
"$TOOL" filter "$REC" -o "$W/h2.mcap" --start-time $MID >/dev/null
"$TOOL" merge "$W/h1.mcap" "$W/h2.mcap" -o "$W/whole.mcap" >"$W/merge.log" 2>&1 || fail "merge: $(cat "$W/merge.log")"
"$TOOL" doctor "$W/whole.mcap" >"$W/doctor-whole.txt" || fail "doctor of the merged file: $(cat "$W/doctor-whole.txt")"
"$TOOL" cat "$W/whole.mcap" >"$W/whole.jsonl"
cmp -s "$W/rec.jsonl" "$W/whole.jsonl" && echo "ok: merge of the two time halves equals the whole ($(wc -l <"$W/rec.jsonl") messages)" ||
  fail "merge of the time halves differs from the whole: $(diff "$W/rec.jsonl" "$W/whole.jsonl" | head -c 600)"
H=$((STEPS / 2))
"$TOOL" filter "$REC" -o "$W/s1.mcap" --end-step $((H - 1)) >/dev/null
"$TOOL" filter "$REC" -o "$W/s2.mcap" --start-step $H >/dev/null
"$TOOL" merge "$W/s1.mcap" "$W/s2.mcap" -o "$W/steps-whole.mcap" >/dev/null || fail "merge of the step halves"
"$TOOL" doctor "$W/steps-whole.mcap" >/dev/null || fail "doctor of the merged step halves"
"$TOOL" cat "$W/steps-whole.mcap" >"$W/steps-whole.jsonl"
/usr/bin/python3 - "$W/rec.jsonl" "$W/steps-whole.jsonl" <<'PY' || fail "merge of the step halves"
import re, sys
# Messages of one take share a log time, and their steps need not grow within
# it (a learning progress of step s+1 before one of step s): the merge puts
# each half's first. So: the same log times in the same order, and at each
# log time the same messages.
def groups(p):
    out = []
    for l in open(p):
        t = int(re.search(r'"recv_ns":(\d+)', l).group(1))
        if not out or out[-1][0] != t:
            out.append((t, []))
        out[-1][1].append(l)
    return [(t, sorted(ls)) for t, ls in out]
a, b = groups(sys.argv[1]), groups(sys.argv[2])
n = sum(len(ls) for _, ls in a)
assert n == sum(len(ls) for _, ls in b), (n, sum(len(ls) for _, ls in b))
assert [t for t, _ in a] == [t for t, _ in b], "the log times differ"
assert a == b, [t for (t, x), (_, y) in zip(a, b) if x != y][:5]
print(f"ok: merge of the two step halves: every one of {n} messages, in log-time order, "
      f"the same at each of {len(a)} log times")
PY

# ---- 5. exit codes
expect() {  # WANT NAME COMMAND...
  local want=$1 name=$2 rc=0
  shift 2
  "$@" >"$W/out.txt" 2>"$W/err.txt" || rc=$?
  [[ $rc -eq $want ]] || fail "$name: exit $rc, want $want: $(cat "$W/err.txt")"
}
expect 2 "filter of a file that is not MCAP" "$TOOL" filter "$W/list.json" -o "$W/x.mcap"
expect 2 "filter --topic no/such" "$TOOL" filter "$REC" -o "$W/x.mcap" --topic no/such
expect 2 "filter with start after end" "$TOOL" filter "$REC" -o "$W/x.mcap" --start-step 5 --end-step 4
expect 2 "filter without -o" "$TOOL" filter "$REC"
expect 2 "filter onto its input" "$TOOL" filter "$REC" -o "$REC"
expect 2 "merge with a missing input" "$TOOL" merge "$REC" "$W/none.mcap" -o "$W/x.mcap"
expect 1 "filter into a missing folder" "$TOOL" filter "$REC" -o "$W/no/dir/x.mcap"
expect 2 "hz of an unknown topic" "$TOOL" hz no/such --domain "$EMPTY"
expect 2 "hz --count 0" "$TOOL" hz iac/transition --domain "$EMPTY" --count 0
SIZE=$(stat -c %s "$REC")
head -c $((SIZE * 2 / 3)) "$REC" >"$W/cut.mcap"
expect 0 "filter of a recording cut short" "$TOOL" filter "$W/cut.mcap" -o "$W/cut-out.mcap"
grep -q "cut short" "$W/err.txt" || fail "filter of a cut file did not warn: $(cat "$W/err.txt")"
"$TOOL" doctor "$W/cut-out.mcap" >/dev/null || fail "the filter of a cut file is not healthy"
cp "$REC" "$W/corrupt.mcap"
printf '\xff\xff\xff\xff' | dd of="$W/corrupt.mcap" bs=1 seek=$((SIZE / 2)) conv=notrunc status=none
expect 1 "filter of a corrupt recording" "$TOOL" filter "$W/corrupt.mcap" -o "$W/corrupt-out.mcap"
"$TOOL" doctor "$W/corrupt-out.mcap" >/dev/null || fail "the filter of a corrupt file is not healthy"
expect 1 "merge with a corrupt input" "$TOOL" merge "$W/corrupt.mcap" "$W/h2.mcap" -o "$W/corrupt-merge.mcap"

# ---- 4. @mcap/core
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "node or npm missing: the @mcap/core check is skipped"
  ((FAILS)) && exit 1
  exit 77
fi
mkdir -p "$NPM"
installed() { [[ -f "$NPM/node_modules/@mcap/core/package.json" && -f "$NPM/node_modules/fzstd/package.json" ]]; }
if ! installed; then
  (
    flock 9
    if ! installed; then
      [[ -f "$NPM/package.json" ]] || echo '{"name":"iac-mcap-check","private":true}' >"$NPM/package.json"
      npm install --prefix "$NPM" --no-audit --no-fund --loglevel=error '@mcap/core@^2' 'fzstd@^0.1'
    fi
  ) 9>"$NPM/.install.lock"
fi
"$TOOL" cat "$W/steps.mcap" >"$W/steps.jsonl"
node "$HERE/mcap_core_read.mjs" "$NPM" "$W/steps.mcap" "$W/steps.jsonl" || fail "@mcap/core on the filtered file"
node "$HERE/mcap_core_read.mjs" "$NPM" "$W/whole.mcap" "$W/whole.jsonl" || fail "@mcap/core on the merged file"
if ((FAILS)); then
  echo "$FAILS check(s) failed"
  exit 1
fi
echo "all checks passed"
