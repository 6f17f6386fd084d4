#!/usr/bin/env bash
# deploy/iac-stack add / remove (docs/distribution.md, "Joining and
# leaving"): a lockstep run of 2 predictor instances; mid-run predictor-3
# joins (add predictor), then predictor-1 leaves cleanly (remove). The run
# must finish (every service exit 0), the joiner must have learnt in regions
# of its own, the leaver must have handed regions over, and `iac-tool export
# --runner-layout` of the recording must give iac-run's trace.csv and
# splits.csv byte for byte.
# With "restart", the joiner is SIGKILLed once it has joined and restarted
# with `iac-stack restart` (it rebuilds from the recording) before the leave.
#   stack_join_test.sh BUILD_DIR [REPLICAS] [restart]
set -uo pipefail
BUILD=$1 R=${2:-1} MODE=${3:-}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=equal_to_iac_run.sh
source "$ROOT/tests/integration/equal_to_iac_run.sh"
STACK=("$ROOT/deploy/iac-stack")
work=$(mktemp -d)
# shellcheck source=test_domain.sh
source "$ROOT/tests/integration/test_domain.sh"
claim_domain 60 40
export IAC_BUILD_DIR=$BUILD
trap '"${STACK[@]}" down --out "$work/stack" --grace 2 >/dev/null 2>&1; [[ -n "${KEEP:-}" ]] || rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; tail -n 12 "$work"/stack/logs/predictor-*.log; exit 1; }
rc_of() { cat "$work/stack/rc/$1" 2>/dev/null; }
# Long enough that the join (some 3 s from `add`), the kill and the leave all
# come mid-run at the lockstep rate of a quiet machine (some 6,000 steps/s):
# with 20,000 the joiner was once killed after the run had ended.
steps=40000
"${STACK[@]}" up --predictors 2 --replicas "$R" --domain "$domain" --set steps=$steps \
  --set regions.split_threshold=100 --out "$work/stack" --no-dashboard --no-bridge >"$work/up.log" 2>&1 ||
  { cat "$work/up.log"; fail "the stack did not come up"; }
sleep 0.5
"${STACK[@]}" add predictor --out "$work/stack" >"$work/add.log" 2>&1 ||
  { cat "$work/add.log"; fail "add predictor failed"; }
cat "$work/add.log"
sleep 0.5
if [[ "$MODE" == restart ]]; then
  kill -KILL "$(cat "$work/stack/pids/predictor-3.pid")"
  "${STACK[@]}" restart predictor-3 --out "$work/stack" >"$work/restart.log" 2>&1 ||
    { cat "$work/restart.log"; fail "restart predictor-3 failed"; }
  for _ in $(seq 1 300); do grep -q "recovered from" "$work/stack/logs/predictor-3.log" && break; sleep 0.1; done
  grep -o "recovered from [^ ]* in [0-9.]* s: [a-z]* [0-9]* [a-z]*, [0-9]* errors equal" \
    "$work/stack/logs/predictor-3.log" || fail "predictor-3 did not recover"
fi
[[ -z "$(rc_of world_bridge)" ]] || fail "the run ended before the leave"
"${STACK[@]}" remove predictor-1 --out "$work/stack" >"$work/remove.log" 2>&1 ||
  { cat "$work/remove.log"; fail "remove predictor-1 failed"; }
cat "$work/remove.log"
for _ in $(seq 1 1800); do [[ -n "$(rc_of recorder)" ]] && break; sleep 0.1; done
for s in world_bridge predictor-1 predictor-2 predictor-3 assessor selector recorder; do
  [[ "$(rc_of "$s")" == 0 ]] || fail "$s ended with '$(rc_of "$s")' (empty: still running after 180 s)"
done
grep -q "left before step [0-9]* (change 2): handed [1-9][0-9]* regions" "$work/stack/logs/predictor-1.log" ||
  fail "predictor-1 did not hand regions over"
kept=$(grep -o "keeps [0-9]* exemplars" "$work/stack/logs/predictor-3.log" | tail -1 | grep -o "[0-9]*")
((${kept:-0} > 0)) || fail "predictor-3 learnt in no region of its own"
expect_equal_to_iac_run "$BUILD" "$work/stack" "$work"
echo "ok: $steps steps, R = $R, predictor-3 joined and predictor-1 left, equal to iac-run; predictor-3 keeps $kept exemplars"
grep -ho "left before step .*" "$work/stack/logs/predictor-1.log" | sed 's/^/  predictor-1 /'
exit 0
