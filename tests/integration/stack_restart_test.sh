#!/usr/bin/env bash
# deploy/iac-stack restart (docs/distribution.md, "Restart from the
# recording"): `up` a lockstep run with one predictor, SIGKILL a service at a
# random moment, `restart` it; the run must finish (every service exit 0) and
# `iac-tool export --runner-layout` of its recording must give iac-run's
# trace.csv and splits.csv byte for byte.
#   stack_restart_test.sh BUILD_DIR [SERVICE] [SEED]
#     SERVICE: predictor (default) or selector; SEED picks the moment (default 5)
set -uo pipefail
BUILD=$1 SERVICE=${2:-predictor} SEED=${3:-5}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
STACK=("$ROOT/deploy/iac-stack")
work=$(mktemp -d)
domain=$((20 + $$ % 40))
export IAC_BUILD_DIR=$BUILD
trap '"${STACK[@]}" down --out "$work/stack" --grace 2 >/dev/null 2>&1; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; tail -n 12 "$work"/stack/logs/*.log; exit 1; }
rc_of() { cat "$work/stack/rc/$1" 2>/dev/null; }

"${STACK[@]}" up --domain "$domain" --set steps=30000 --set regions.split_threshold=100 \
  --out "$work/stack" >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "the stack did not come up"; }
# A moment of the run picked by the seed: 0.1 to 0.6 s after it came up.
sleep "$(awk -v s="$SEED" 'BEGIN { srand(s); printf "%.2f", 0.1 + rand() / 2 }')"
[[ -z "$(rc_of world_bridge)" ]] || fail "the run ended before the kill"
kill -KILL "$(cat "$work/stack/pids/$SERVICE.pid")"
echo "seed $SEED: $SERVICE killed"
"${STACK[@]}" restart "$SERVICE" --out "$work/stack" >"$work/restart.log" 2>&1 ||
  { cat "$work/restart.log"; fail "restart exited with $?"; }
for _ in $(seq 1 1200); do [[ -n "$(rc_of recorder)" ]] && break; sleep 0.1; done
for s in world_bridge predictor assessor selector recorder; do
  [[ "$(rc_of "$s")" == 0 ]] || fail "$s ended with '$(rc_of "$s")' (empty: still running after 120 s)"
done
[[ "$SERVICE" != predictor ]] || grep -q "recovered from .* errors equal the recorded ones" \
  "$work/stack/logs/predictor.log" || fail "the predictor did not say it recovered"
rec=$(ls "$work"/stack/*.mcap)
"$BUILD/services/iac-tool" export "$rec" --runner-layout "$work/export" >/dev/null 2>&1 || fail "export"
"$BUILD/services/runner/iac-run" --config "$work/stack/experiment.json" --out "$work/ref" -q \
  >/dev/null 2>&1 || fail "iac-run"
for f in trace.csv splits.csv; do
  cmp -s "$work/export/$f" "$work/ref/$f" ||
    fail "$f differs from iac-run's: $(diff "$work/export/$f" "$work/ref/$f" | head -4)"
done
echo "ok: 30000 steps with $SERVICE killed and restarted equal iac-run" \
  "($(grep -o 'recovered from .*' "$work/stack/logs/$SERVICE.log" | head -1))"
