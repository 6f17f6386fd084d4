#!/usr/bin/env bash
# Tests deploy/iac-stack (up, status, logs, down, run, and its failures) on
# stand-ins for the five services, the dashboard and iac-tool: small shell scripts with
# their names. A stand-in service logs what the real one logs and "publishes"
# its status as a file in $FAKE_STATUS (role, run, state, step, pid); the
# stand-in `iac-tool status` prints those files as the real one prints the
# ServiceStatus topic. So the launcher's process handling, and its use of
# the reported states and steps, are checked without DDS. The real stack
# runs in the integration tests and in the main job.
#
#   tests/deploy/launcher_fake_stack.sh PATH/TO/iac-run
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
RUNNER=${1:?usage: $0 PATH/TO/iac-run}
STACK=$ROOT/deploy/iac-stack
TMP=$(mktemp -d)
FAILS=0
cleanup() {
  "$STACK" down --out "$TMP/out" --grace 1 >/dev/null 2>&1 || true
  rm -rf "$TMP"
}
trap cleanup EXIT

fail() {
  echo "FAIL: $*"
  FAILS=$((FAILS + 1))
}
ok() { echo "ok: $* (${SECONDS}s)"; }
# check WHAT COMMAND...: ok if COMMAND succeeds, else a failure naming WHAT.
check() {
  local what=$1
  shift
  if "$@"; then ok "$what"; else fail "$what"; fi
}

# The stand-ins, under a build folder of their own (IAC_BUILD_DIR).
export IAC_BUILD_DIR=$TMP/build
mkdir -p "$IAC_BUILD_DIR/services/runner"
ln -s "$(realpath "$RUNNER")" "$IAC_BUILD_DIR/services/runner/iac-run"
export FAKE_STATUS=$TMP/status
mkdir -p "$FAKE_STATUS"
cat >"$TMP/fake" <<'EOF'
#!/usr/bin/env bash
# A stand-in service: logs its command line and environment, reports ready,
# records (recorder) or steps (world bridge), stops on SIGTERM. Its status
# goes to $FAKE_STATUS/NAME, except with FAKE_SILENT=BINARY: that one logs
# that it is ready but reports nothing.
name=$(basename "$0")
role=${name#iac-}
role=${role//-/_}
echo "argv: $*"
echo "env: CYCLONEDDS_URI=$CYCLONEDDS_URI"
out="" steps=0 run="" prev=""
for a in "$@"; do
  [[ $prev == --out ]] && out=$a
  [[ $prev == --run-id ]] && run=$a
  [[ $prev == --config ]] && steps=$(sed -n 's/^  "steps": \([0-9]*\).*/\1/p' "$a")
  prev=$a
done
# report STATE STEP: what the real service publishes on ServiceStatus (and
# logs, on a change).
cur=""
report() {
  [[ -n $cur && $cur != "$1" ]] && echo "state $cur -> $1 (step $2)"
  cur=$1
  [[ "${FAKE_SILENT:-}" == "$name" ]] && return
  echo "$role $run $1 $2 $$" >"$FAKE_STATUS/$role.tmp"
  mv "$FAKE_STATUS/$role.tmp" "$FAKE_STATUS/$role"
}
[[ "${FAKE_FAIL:-}" == "$name" ]] && { echo "iac-x: error: steps: bad"; exit 2; }
if [[ "${FAKE_STUBBORN:-}" == "$name" ]]; then trap '' TERM; else trap 'report stopping 0; exit 0' TERM; fi
report starting 0
sleep 0.2
report ready 0
if [[ $name == iac-world-bridge ]]; then
  report running 0
  for ((i = 1; i <= steps; i++)); do
    report running "$i"
    sleep 0.01
  done
  report done "$steps"
  sleep 1  # the linger
  exit 0
fi
while :; do
  [[ -n $out ]] && echo '{"topic":"x"}' >>"$out"
  sleep 0.1
done
EOF
chmod +x "$TMP/fake"
# The stand-in `iac-tool status`: the statuses of the run --run-id names, as
# `iac-tool status` prints them; its command line goes to $FAKE_STATUS.args.
cat >"$IAC_BUILD_DIR/services/iac-tool" <<'EOF'
#!/usr/bin/env bash
[[ $1 == status ]] || exit 2
echo "$*" >"$FAKE_STATUS.args"
run="" prev=""
for a in "$@"; do
  [[ $prev == --run-id ]] && run=$a
  prev=$a
done
sleep 0.1
echo "SERVICE ROLE STATE STEP PID MESSAGE"
for f in "$FAKE_STATUS"/*; do
  [[ $f == *.tmp ]] && continue
  read -r role r state step pid <"$f" || continue
  [[ $r == "$run" ]] || continue
  kill -0 "$pid" 2>/dev/null || continue  # a heartbeat comes only from a live process
  echo "$role $role $state $step $pid -"
done
EOF
chmod +x "$IAC_BUILD_DIR/services/iac-tool"
for s in recorder:iac-recorder dashboard:iac-dashboard predictor:iac-predictor assessor:iac-assessor \
  selector:iac-selector world_bridge:iac-world-bridge foxglove_bridge:iac-foxglove-bridge; do
  mkdir -p "$IAC_BUILD_DIR/services/${s%%:*}"
  cp "$TMP/fake" "$IAC_BUILD_DIR/services/${s%%:*}/${s#*:}"
done
OUT=$TMP/out

# up: every service starts, with the loopback XML, and reports ready.
if "$STACK" up --out "$OUT" --domain 201 --run-id fake-1 --set steps=100000 >"$TMP/up.log" 2>&1; then
  ok "up"
else
  fail "up failed: $(cat "$TMP/up.log")"
fi
xml=$ROOT/deploy/cyclonedds-loopback.xml
for s in recorder predictor assessor selector world_bridge; do
  log=$OUT/logs/$s.log
  grep -q "env: CYCLONEDDS_URI=file://$xml$" "$log" || fail "$s: CYCLONEDDS_URI is not the loopback XML"
  grep -q -- "--dds-config $xml " "$log" || fail "$s: --dds-config is not the loopback XML"
  grep -q -- "--domain 201 --run-id fake-1 " "$log" || fail "$s: not given the domain and run id"
done
grep -q -- "--out $OUT/fake-1.mcap" "$OUT/logs/recorder.log" || fail "the recorder is not told to write into $OUT"
# The dashboard: an observer on port 8080, no role in --stack.
grep -q -- "--domain 201 --run-id fake-1 --dds-config $xml --port 8080$" "$OUT/logs/dashboard.log" ||
  fail "the dashboard is not given the domain, run id, loopback XML and port 8080"
! grep -q -- "--stack" "$OUT/logs/dashboard.log" || fail "the dashboard is given --stack"
"$STACK" up --dry-run --out "$TMP/dry" --dashboard-port 9191 >"$TMP/dry.txt"
grep -q "iac-dashboard .* --port 9191$" "$TMP/dry.txt" || fail "--dashboard-port 9191 does not reach the dashboard"
"$STACK" up --dry-run --out "$TMP/dry" --no-dashboard >"$TMP/dry.txt"
! grep -q "iac-dashboard" "$TMP/dry.txt" || fail "--no-dashboard starts a dashboard"
rc=0
"$STACK" up --dry-run --out "$TMP/dry" --dashboard-port 0 >/dev/null 2>&1 || rc=$?
[[ $rc == 2 ]] || fail "--dashboard-port 0 is not a usage error (exit $rc)"
[[ $(grep -c '"steps": 100000' "$OUT/experiment.json") == 1 ]] || fail "--set did not reach $OUT/experiment.json"

check "the states are read on the up's domain, of its run" \
  grep -q -- "--domain 201 --run-id fake-1 --dds-config $xml " "$FAKE_STATUS.args"

# status: seven alive, with the state and step they report; logs: one
# service's log.
if "$STACK" status --out "$OUT" >"$TMP/status.log" 2>&1 &&
  [[ $(grep -c ' alive ' "$TMP/status.log") == 7 ]]; then
  ok "status shows seven services alive (the dashboard and the Foxglove bridge among them)"
else
  fail "status: $(cat "$TMP/status.log")"
fi
check "status shows the reported state" grep -qE '^selector .* alive +ready +0$' "$TMP/status.log"
check "status shows the world's step" grep -qE '^world_bridge .* alive +running +[0-9]+$' "$TMP/status.log"
"$STACK" logs --out "$OUT" -n 50 selector | grep -q 'state starting -> ready' || fail "logs selector"

# A second up on the same folder is refused.
if "$STACK" up --out "$OUT" >"$TMP/up2.log" 2>&1; then
  fail "a second up was accepted"
else
  check "a second up is refused" grep -q 'already running' "$TMP/up2.log"
fi

# down: every process ends, the recorder last.
"$STACK" down --out "$OUT" >"$TMP/down.log" 2>&1 || fail "down: $(cat "$TMP/down.log")"
if "$STACK" status --out "$OUT" >"$TMP/status2.log" 2>&1; then
  fail "status succeeds after down"
fi
check "down stops all seven" test "$(grep -c 'dead: exit 0' "$TMP/status2.log")" = 7
[[ $(tail -n 1 "$TMP/down.log") == *"recorder: stopped"* ]] || fail "the recorder was not stopped last: $(cat "$TMP/down.log")"

# run: up, the world bridge's steps, down, summary.
if "$STACK" run --out "$OUT" --domain 201 --set steps=100 --grace 1 --drain 1 >"$TMP/run.log" 2>&1; then
  ok "run"
else
  fail "run failed: $(cat "$TMP/run.log")"
fi
python3 - "$OUT/summary.json" <<'PY' || fail "summary.json: $(cat "$OUT/summary.json" 2>&1)"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["status"] == "ok", s
assert s["steps_configured"] == 100 and s["last_step_reported"] == 100, s
assert s["recording_bytes"] and s["recording_bytes"] > 0, s
assert s["exit_status"]["world_bridge"] == 0, s
PY
[[ -s "$OUT/summary.txt" ]] || fail "no summary.txt"
"$STACK" status --out "$OUT" 2>/dev/null | grep -q ' alive ' && fail "services left alive after run"

# A service that fails at start is named, and nothing is left running.
if FAKE_FAIL=iac-assessor "$STACK" up --out "$OUT" >"$TMP/bad.log" 2>&1; then
  fail "up succeeded with a failing assessor"
else
  check "a failing service is named" grep -q 'service assessor did not come up: exited with status 2' "$TMP/bad.log"
  check "with the end of its log" grep -q 'steps: bad' "$TMP/bad.log"
fi
"$STACK" status --out "$OUT" 2>/dev/null | grep -q ' alive ' && fail "services left alive after a failed up"

# A service that logs "ready" but reports nothing is not up: the launcher
# goes by the reported state, not by the log.
if FAKE_SILENT=iac-selector "$STACK" up --out "$OUT" --timeout 3 --set steps=100000 >"$TMP/silent.log" 2>&1; then
  fail "up succeeded with a selector that reports no state"
else
  check "a service that reports nothing is named" \
    grep -q 'service selector did not come up: not up after 3s (state: not heard from)' "$TMP/silent.log"
fi
"$STACK" status --out "$OUT" 2>/dev/null | grep -q ' alive ' && fail "services left alive after a silent selector"

# A bad config is refused before anything starts.
if "$STACK" up --out "$OUT" --set policy.epsilon=7 >"$TMP/cfg.log" 2>&1; then
  fail "a bad --set was accepted"
else
  check "a bad config is refused, naming the field" grep -q 'policy.epsilon' "$TMP/cfg.log"
fi

# A service that ignores SIGTERM gets SIGKILL after the grace period.
FAKE_STUBBORN=iac-predictor "$STACK" up --out "$OUT" --set steps=100000 >/dev/null 2>&1 || fail "up (stubborn)"
"$STACK" down --out "$OUT" --grace 1 >"$TMP/kill.log" 2>&1 || true
check "SIGKILL after the grace period" grep -q 'predictor: still running 1s after SIGTERM, sending SIGKILL' "$TMP/kill.log"
check "reported as killed" grep -q 'predictor: stopped (killed by signal 9' "$TMP/kill.log"

# A stale PID file whose number now belongs to another program: that
# program is neither counted as the service nor signalled.
sleep 60 &
other=$!
echo "$other" >"$OUT/pids/selector.pid"
rm -f "$OUT/rc/selector"
"$STACK" status --out "$OUT" 2>/dev/null | grep -q '^selector .* alive ' && fail "a foreign PID counts as the selector"
"$STACK" down --out "$OUT" --grace 1 >/dev/null 2>&1 || true
check "a foreign PID is not signalled" kill -0 "$other"
kill "$other" 2>/dev/null || true

# The Foxglove bridge: on --bridge-port (or IAC_BRIDGE_PORT), left out with
# --no-bridge, and with --secure; a port out of range is a usage error.
bridge_on() { grep 'iac-foxglove-bridge' "$TMP/dry.log" | grep -q -- "--port $1\$"; }
"$STACK" up --out "$OUT" --dry-run --bridge-port 9876 >"$TMP/dry.log" 2>&1
check "--bridge-port reaches the bridge" bridge_on 9876
IAC_BRIDGE_PORT=9877 "$STACK" up --out "$OUT" --dry-run >"$TMP/dry.log" 2>&1
check "IAC_BRIDGE_PORT reaches the bridge" bridge_on 9877
"$STACK" up --out "$OUT" --dry-run --no-bridge >"$TMP/dry.log" 2>&1
check "--no-bridge starts no bridge" test "$(grep -c iac-foxglove-bridge "$TMP/dry.log")" = 0
check "--no-bridge starts the six" test "$(grep -c '^CYCLONEDDS_URI=' "$TMP/dry.log")" = 6
"$STACK" up --out "$OUT" --dry-run --bridge-port 70000 >"$TMP/dry.log" 2>&1 && fail "--bridge-port 70000 accepted"
check "--bridge-port 70000 is refused" grep -q -- '--bridge-port (or IAC_BRIDGE_PORT) must be a TCP port' "$TMP/dry.log"

if ((FAILS)); then
  echo "$FAILS check(s) failed; the launcher's output:"
  for f in "$TMP"/*.log; do
    echo "== $(basename "$f")"
    cat "$f"
  done
  exit 1
fi
echo "all launcher checks passed"
