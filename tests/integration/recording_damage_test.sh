#!/usr/bin/env bash
# A stack run whose recording is cut short (docs/deploy.md, "A full disk";
# docs/mcap.md, "Crash safety and recovery"):
#   recording_damage_test.sh BUILD_DIR full-disk   the output folder is a 16 MiB
#       tmpfs that the recording fills (root: mounted and removed here; exit 77
#       with the reason when it cannot be mounted)
#   recording_damage_test.sh BUILD_DIR kill        the recorder is SIGKILLed
#       once the stack is up and its file holds 300 KiB
# Either way the run fails (exit 1), summary.txt and summary.json are
# written whole, every service's log is there, and `iac-tool export
# --runner-layout` gives a trace.csv and splits.csv that are prefixes, byte
# for byte, of those of iac-run with the same config (the stack's
# experiment.json): steps 0..K-1, 100 at least (a row also needs the step's
# prediction error). Then:
# - full-disk: the recorder's log has the exact error, naming the file and
#   the free space of its file system, and the summary quotes it; the
#   recorder closed the file at its last flush: `doctor` finds it healthy
#   with the messages the recorder says it kept, one chunk's fewer than it
#   was given; `info` shows the failure;
# - kill: `doctor` and `info` exit 1 saying it is cut short and what is
#   readable; nothing a copy taken just before the kill holds is lost.
set -uo pipefail
BUILD=$1 MODE=$2
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# The stack's Foxglove bridge on a port of its own (tests run in parallel).
export IAC_BRIDGE_PORT=$("$ROOT/tests/free-port")
TOOL=$BUILD/services/iac-tool
work=$(mktemp -d)
mnt=""
skip() {
  echo "SKIP: $*"
  exit 77
}
fail() {
  echo "FAIL: $*"
  tail -n 20 "$work/run.log" 2>/dev/null
  exit 1
}
cleanup() {
  IAC_BUILD_DIR=$BUILD "$ROOT/deploy/iac-stack" down --out "$out" --grace 2 >/dev/null 2>&1
  [[ -n "$mnt" ]] && { umount "$mnt" || umount -l "$mnt"; }
  rm -rf "$work"
}

# A DDS domain of this test's own: claimed, as TestDomain() does
# (tests/integration/stack.cc), with a lock on /tmp/iac-test-domain-N held
# until the test ends.
claim_domain() {
  local i d h=$(($$ * 7919 + ${#MODE}))
  for ((i = 0; i < 130; i++)); do
    d=$((100 + (h + i) % 130))
    exec {LOCK_FD}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
    if flock -n "$LOCK_FD"; then
      DOMAIN=$d
      return 0
    fi
    exec {LOCK_FD}>&-
  done
  fail "no free DDS domain in [100, 230)"
}

case "$MODE" in
  full-disk)
    ((EUID == 0)) || skip "mounting a tmpfs needs root"
    mnt=$work/disk
    mkdir -p "$mnt"
    if ! mount -t tmpfs -o size=16m tmpfs "$mnt" 2>"$work/mount.err"; then
      mnt=""
      skip "cannot mount a tmpfs: $(cat "$work/mount.err")"
    fi
    out=$mnt/stack
    steps=400000
    snapshots=(--snapshot-every 1000)  # on the same disk: they stop, the recording's reserve kept
    ;;
  kill)
    out=$work/stack
    steps=100000
    snapshots=()
    ;;
  *)
    echo "usage: $0 BUILD_DIR full-disk|kill" >&2
    exit 2
    ;;
esac
trap cleanup EXIT
claim_domain
run=damage-$MODE

# The stack's own manifest, the recorder writing small uncompressed chunks.
sed 's|^\(recorder .*\)$|\1 --compression none --chunk-kib 16 --flush-seconds 0.2|' \
  "$ROOT/deploy/services.conf" >"$work/services.conf"
IAC_STACK_MANIFEST=$work/services.conf IAC_BUILD_DIR=$BUILD timeout 240 "$ROOT/deploy/iac-stack" run \
  --domain "$DOMAIN" --run-id "$run" --set steps=$steps --set seed=5 --out "$out" --stall 30 \
  --grace 3 --no-dashboard --no-bridge "${snapshots[@]}" >"$work/run.log" 2>&1 &
launcher=$!
rec=$out/$run.mcap

if [[ "$MODE" == kill ]]; then
  for _ in $(seq 1 300); do grep -q "every service came up" "$work/run.log" && break; sleep 0.1; done
  grep -q "every service came up" "$work/run.log" || fail "the stack did not come up"
  for _ in $(seq 1 600); do
    (($(stat -c %s "$rec" 2>/dev/null || echo 0) >= 300 * 1024)) && break
    kill -0 "$launcher" 2>/dev/null || break
    sleep 0.1
  done
  (($(stat -c %s "$rec" 2>/dev/null || echo 0) >= 300 * 1024)) || fail "the recording did not reach 300 KiB"
  cp "$rec" "$work/before-kill.mcap"  # what was on disk just before the kill
  kill -KILL "$(cat "$out/pids/recorder.pid")"
fi
wait "$launcher"
rc=$?
[[ $rc == 1 ]] || fail "iac-stack run exited with $rc, not 1 (the recorder failed)"

# ---- the recorder's error and what it closed (full disk), the summary and the logs
if [[ "$MODE" == full-disk ]]; then
  verdict=healthy
  line=$(grep -m1 'the recording failed' "$out/logs/recorder.log") || fail "no error in the recorder's log"
  want="the recording failed: MCAP writer: MCAP: cannot write $rec: No space left on device \(([0-9]+) bytes free of 16777216 on $out\) \(([0-9]+) KiB of reserve freed\)"
  [[ "$line" =~ \[error\]\ $want$ ]] || fail "the recorder's error is not the one expected: $line"
  free=${BASH_REMATCH[1]} freed=${BASH_REMATCH[2]}
  ((freed >= 256)) || fail "only $freed KiB of reserve freed"
  echo "the recorder's error: ${line#*\[error\] }"
  closed="$rec closed at its last flush, complete with its summary: ([0-9]+) messages kept of the ([0-9]+) handed to its writer"
  [[ "$(grep -m1 'closed at its last flush' "$out/logs/recorder.log")" =~ \[error\]\ $closed$ ]] ||
    fail "the recorder did not close the file: $(tail -4 "$out/logs/recorder.log")"
  kept=${BASH_REMATCH[1]} given=${BASH_REMATCH[2]}
  # What the writer was given and is not in the file: the messages of the chunk in flight
  # (about 150 in a 16 KiB chunk of this stack; 600 at most here).
  ((kept > 0 && given >= kept && given - kept <= 600)) || fail "$kept messages kept of $given"
  echo "messages: $given handed to the writer, $kept kept (free at the failure: $free bytes; reserve freed: $freed KiB)"
  grep -q "^missed       [0-9]* samples (the recorder's count); $((given - kept)) more not written (a write failed)$" \
    "$out/summary.txt" || fail "summary.txt lacks the unwritten samples: $(grep '^missed' "$out/summary.txt")"
  grep -qxF "error        recorder: ${line#*\[error\] }" "$out/summary.txt" ||
    fail "summary.txt does not quote the error: $(grep '^error' "$out/summary.txt")"
  # The predictor's snapshots on the same disk: once too little is free, one
  # error naming the file and why, the newest whole snapshot kept, and the
  # predictor goes on to the end (exit 0; docs/distribution.md, "Snapshots").
  snap=$(grep -m1 "snapshot before step [0-9]* not written" "$out/logs/predictor.log") ||
    fail "the predictor's snapshots never failed on the full disk"
  want="snapshot before step ([0-9]+) not written: not writing $out/snapshots/predictor/snapshot-0*([0-9]+)\.iacsnap: it needs [0-9]+ bytes and $out/snapshots/predictor has [0-9]+ free, less than that plus the 4 MiB left for the recording; the previous snapshot is kept and the run goes on"
  [[ "$snap" =~ \[error\]\ $want$ && ${BASH_REMATCH[1]} == "${BASH_REMATCH[2]}" ]] ||
    fail "the predictor's snapshot error is not the one expected: $snap"
  newest=$(ls "$out/snapshots/predictor"/snapshot-*.iacsnap | sort | tail -1)
  tail -c +13 "$newest" | zstd -tq || fail "the newest snapshot $newest is not whole"
  [[ "$(cat "$out/rc/predictor")" == 0 ]] || fail "the predictor ended with $(cat "$out/rc/predictor")"
  echo "the predictor's first failed snapshot: ${snap#*\[error\] }; newest kept: ${newest##*/}"
else
  verdict=truncated
fi
[[ -s "$out/summary.txt" && -s "$out/summary.json" ]] || fail "no summary in $out"
/usr/bin/python3 - "$out/summary.json" "$MODE" "$verdict" <<'PY' || fail "summary.json: $(head -c 1500 "$out/summary.json")"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["status"] == "failed", s["status"]
assert s["recording_check"]["verdict"] == sys.argv[3], s["recording_check"]
assert s["recorded"]["transitions"] == s["recording_check"]["steps"] > 0, s["recorded"]
assert s["exit_status"]["recorder"] == (1 if sys.argv[2] == "full-disk" else 137), s["exit_status"]
PY
tail -n 1 "$out/summary.txt" | grep -q '^exit status \|^error ' || fail "summary.txt is not whole"
if [[ "$MODE" == full-disk ]]; then
  grep -q "^recording .* bytes): healthy$" "$out/summary.txt" || fail "summary.txt: $(cat "$out/summary.txt")"
else
  grep -q "^recording .*damaged: cut short at byte" "$out/summary.txt" || fail "summary.txt: $(cat "$out/summary.txt")"
fi
for s in recorder predictor assessor selector world_bridge; do
  head -n 1 "$out/logs/$s.log" | grep -q "^# " || fail "the log of $s lost its first line"
done
[[ ! -e "$out/.summary-reserve" ]] || fail "the launcher's reserve is left behind"

# ---- doctor, info and export of the recording
"$TOOL" doctor "$rec" >"$work/doctor.txt" 2>"$work/doctor.err"
rc=$?
"$TOOL" doctor --json "$rec" >"$work/doctor.json" 2>/dev/null
read -r steps_read first last lost messages < <(/usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
print(d["steps"], d["first_step"], d["last_step"], d["bytes"] - d["readable_end"], d["messages"])' "$work/doctor.json")
((steps_read > 100 && first == 0 && last == steps_read - 1)) ||
  fail "doctor read steps $first..$last ($steps_read): not 0..K-1"
if [[ "$MODE" == full-disk ]]; then
  [[ $rc == 0 ]] || fail "doctor exited with $rc, not 0: $(cat "$work/doctor.txt")"
  grep -qx "verdict    healthy" "$work/doctor.txt" || fail "doctor: $(cat "$work/doctor.txt")"
  ((messages == kept)) || fail "doctor read $messages messages, the recorder kept $kept"
  "$TOOL" info "$rec" >"$work/info.txt" 2>"$work/info.err" || fail "info: $(cat "$work/info.err")"
  grep -q "unwritten.*$((given - kept))" "$work/info.txt" || fail "info lacks the unwritten count: $(cat "$work/info.txt")"
  grep -qF "No space left on device" "$work/info.txt" || fail "info lacks the failure: $(cat "$work/info.txt")"
  "$TOOL" export "$rec" --runner-layout "$work/export" >"$work/export.txt" 2>"$work/export.err" ||
    fail "export: $(cat "$work/export.err")"
  [[ ! -s "$work/export.err" ]] || fail "export warned: $(cat "$work/export.err")"
else
  [[ $rc == 1 ]] || fail "doctor exited with $rc, not 1: $(cat "$work/doctor.txt")"
  grep -q "^verdict    damaged: cut short at byte [0-9]* of $(stat -c %s "$rec") " "$work/doctor.txt" ||
    fail "doctor: $(cat "$work/doctor.txt")"
  # What is lost is the record in flight: one 16 KiB chunk and its message indexes at most.
  ((lost <= 20 * 1024)) || fail "$lost bytes after the last complete record"
  # Nothing on disk before the kill is lost: every message read from the copy is read now.
  before=$("$TOOL" doctor --json "$work/before-kill.mcap" 2>/dev/null |
    /usr/bin/python3 -c 'import json, sys; print(json.load(sys.stdin)["messages"])')
  ((before > 0 && messages >= before)) || fail "$messages messages read, $before before the kill"
  echo "messages: $before on disk before the kill, $messages after"
  "$TOOL" info "$rec" >/dev/null 2>"$work/info.err" && fail "info exited 0 on a cut recording"
  grep -q "is cut short .*readable up to its last complete chunk" "$work/info.err" || fail "info: $(cat "$work/info.err")"
  "$TOOL" export "$rec" --runner-layout "$work/export" >"$work/export.txt" 2>"$work/export.err" ||
    fail "export: $(cat "$work/export.err")"
  grep -q "is cut short" "$work/export.err" || fail "export did not warn: $(cat "$work/export.err")"
fi
"$BUILD/services/runner/iac-run" --config "$out/experiment.json" --set steps=$((steps_read + 10)) \
  --out "$work/ref" -q >/dev/null 2>&1 || fail "iac-run"
# A row needs the step's prediction error too, which may trail its transition.
rows=$(($(wc -l <"$work/export/trace.csv") - 1))
((rows > 100 && rows <= steps_read)) || fail "export wrote $rows steps of the $steps_read read"
for f in trace.csv splits.csv; do
  n=$(wc -l <"$work/export/$f")
  head -n "$n" "$work/ref/$f" | cmp -s - "$work/export/$f" ||
    fail "$f is not a prefix of iac-run's: $(head -n "$n" "$work/ref/$f" | diff - "$work/export/$f" | head -4)"
done
cat "$work/doctor.txt"
echo "ok ($MODE): $((last + 1)) steps recorded, $lost bytes lost; $rows steps and" \
  "$(($(wc -l <"$work/export/splits.csv") - 1)) split lines equal iac-run's; summary and logs whole"
