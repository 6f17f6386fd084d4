#!/usr/bin/env bash
# ctest foxglove_bridge_stack (docs/foxglove.md, "Verification"):
#   bridge_stack_check.sh BUILD_DIR NPM_DIR WORK_DIR
# A real lockstep stack (deploy/iac-stack run, the Foxglove bridge on a free
# port of its own, its socket buffers cut to 16 KiB, its per-client queue
# 4096 messages) on a domain of its own. While it runs,
# bridge_client.mjs connects Foxglove's own client
# (@foxglove/ws-protocol over the `ws` package), which takes the world spec,
# the transitions and the learning progress, and a slow client that
# subscribes to everything and stops reading. Then:
# - the run finished, every step recorded: the slow client did not slow it;
# - the bridge logged the slow client once, and its drops when it left;
# - bridge_client.mjs compare: the channels, the live messages against the
#   recording (bytes, and Foxglove's decoding against iac-tool cat), and the
#   topics of deploy/foxglove-layout.json.
# Exits 77 (ctest SKIP) only when node or npm is missing.
set -euo pipefail
BUILD=$1 NPM=$2 W=$3
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
TOOL=$BUILD/services/iac-tool
STEPS=20000
export CYCLONEDDS_URI=file://$ROOT/deploy/cyclonedds-loopback.xml IAC_BUILD_DIR=$BUILD
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "SKIP: node or npm is not installed"
  exit 77
fi
FAILS=0
fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
rm -rf "$W"
mkdir -p "$W"
cleanup() {
  [[ -n "${launcher:-}" ]] && kill "$launcher" 2>/dev/null && wait "$launcher" 2>/dev/null
  "$ROOT/deploy/iac-stack" down --out "$W/out" --grace 2 >/dev/null 2>&1 || true
}
trap cleanup EXIT

# A DDS domain of this test's own, claimed as TestDomain() does
# (tests/integration/stack.cc), and a TCP port the system says is free.
for ((i = 0; i < 130; i++)); do
  d=$((100 + ($$ * 7919 + 17 + i) % 130))
  exec {lock}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
  if flock -n "$lock"; then DOM=$d; break; fi
  exec {lock}>&-
done
[[ -n "${DOM:-}" ]] || { echo "FAIL: no free DDS domain in [100, 230)"; exit 1; }
PORT=$("$ROOT/tests/free-port")

# A port that is taken: the bridge says so and exits 1 (docs/cli.md).
BRIDGE=$BUILD/services/foxglove_bridge/iac-foxglove-bridge
/usr/bin/python3 -c 'import socket, sys, time
s = socket.socket(); s.bind(("127.0.0.1", int(sys.argv[1]))); s.listen(); time.sleep(20)' "$PORT" &
holder=$!
sleep 0.3
rc=0
"$BRIDGE" --domain "$DOM" --port "$PORT" --linger 0 >"$W/taken.log" 2>&1 || rc=$?
kill "$holder" 2>/dev/null
wait "$holder" 2>/dev/null || true
[[ $rc == 1 ]] || fail "the bridge on a taken port exited with $rc, not 1"
grep -q "^iac-foxglove-bridge: error: cannot start: cannot listen on 127.0.0.1:$PORT: Address already in use" \
  "$W/taken.log" || fail "the bridge on a taken port: $(cat "$W/taken.log")"

# @foxglove/ws-protocol, ws, and the readers of the recorder's checks.
mkdir -p "$NPM"
pkgs=(@mcap/core fzstd @foxglove/omgidl-parser @foxglove/omgidl-serialization @foxglove/ws-protocol ws)
installed() {
  local p
  for p in "${pkgs[@]}"; do [[ -f "$NPM/node_modules/$p/package.json" ]] || return 1; done
}
(
  flock 9
  if ! installed; then
    [[ -f "$NPM/package.json" ]] || echo '{"name":"iac-mcap-check","private":true}' >"$NPM/package.json"
    npm install --prefix "$NPM" --no-audit --no-fund --loglevel=error '@mcap/core@^2' 'fzstd@^0.1' \
      '@foxglove/omgidl-parser@^1' '@foxglove/omgidl-serialization@^1' '@foxglove/ws-protocol@^0.8' 'ws@^8'
  fi
) 9>"$NPM/.install.lock"

# The stack's own manifest, the bridge's socket buffers cut to 16 KiB, so
# that the slow client's drops do not hang on how much the kernel buffers,
# and its per-client queue raised to 4096 messages, so that Foxglove's client
# loses nothing on a loaded machine (1 s of the run at some 4000 samples/s).
sed 's|^\(foxglove_bridge .*\)$|\1 --client-queue 4096 --socket-kib 16|' "$ROOT/deploy/services.conf" \
  >"$W/services.conf"
grep -q -- '--client-queue 4096' "$W/services.conf" || { echo "FAIL: no foxglove_bridge in deploy/services.conf"; exit 1; }
t0=$SECONDS
IAC_STACK_MANIFEST=$W/services.conf timeout 120 "$ROOT/deploy/iac-stack" run --out "$W/out" --domain "$DOM" \
  --run-id foxcheck --bridge-port "$PORT" --no-dashboard --set steps=$STEPS --set seed=3 --stall 20 >"$W/run.log" 2>&1 &
launcher=$!
node "$HERE/bridge_client.mjs" live "$NPM" "ws://127.0.0.1:$PORT" "$W/live.json" 90 || fail "the live clients"
rc=0
wait "$launcher" || rc=$?
launcher=""
echo "the stack ran $STEPS steps in $((SECONDS - t0)) s with both clients connected"
[[ $rc == 0 ]] || fail "iac-stack run exited with $rc: $(tail -20 "$W/run.log")"

# The run was not slowed: every step made and recorded.
REC=$W/out/foxcheck.mcap
LOG=$W/out/logs/foxglove_bridge.log
"$TOOL" info --json "$REC" >"$W/info.json" || fail "iac-tool info $REC"
/usr/bin/python3 - "$W/info.json" "$STEPS" <<'PY' || fail "the recording: $(head -c 1500 "$W/info.json")"
import json, sys
j, steps = json.load(open(sys.argv[1])), int(sys.argv[2])
counts = {t["topic"]: t["count"] for t in j["topics"]}
assert counts["iac/transition"] == steps and counts["iac/learning_progress"] >= steps, counts
PY
# It reads a stream only once a client subscribes (none before: the run's
# first step came before any client).
grep -q "reading iac/transition: a client subscribed to it" "$LOG" || fail "the bridge never read iac/transition"
grep -q "no longer reading iac/region_stats: no client subscribes to it" "$LOG" ||
  fail "the bridge kept reading iac/region_stats once its only client unsubscribed"
grep -q "client [0-9.:]*: subscribe: no channel 999" "$LOG" || fail "the bridge did not log the bad subscription"
grep -q "reads too slowly: its queue of 4096 messages is full" "$LOG" || fail "the bridge did not log the slow client"
twice=$(grep -o "client [0-9.:]* reads too slowly" "$LOG" | sort | uniq -d)
[[ -z "$twice" ]] || fail "a slow client was logged more than once: $twice"
dropped=$(sed -n 's/.*disconnected: [0-9]* messages sent, \([0-9]*\) dropped.*/\1/p' "$LOG" | sort -n | tail -1)
((${dropped:-0} > 0)) || fail "no client with drops in $LOG: $(grep disconnected "$LOG")"
grep "disconnected" "$LOG" | sed 's/^/  /'

# What came live against the recording, and the layout.
"$TOOL" cat "$REC" >"$W/cat.jsonl" || fail "iac-tool cat $REC"
node "$HERE/bridge_client.mjs" compare "$NPM" "$W/live.json" "$REC" "$W/cat.jsonl" "$ROOT/docs/topics.md" \
  "$ROOT/deploy/foxglove-layout.json" || fail "bridge_client.mjs compare"
((FAILS == 0)) || { echo "FAIL: $FAILS check(s); files in $W"; exit 1; }
echo "ok: the Foxglove bridge served the run live; the slow client lost $dropped messages and slowed nothing"
