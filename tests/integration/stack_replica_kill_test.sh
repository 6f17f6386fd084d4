#!/usr/bin/env bash
# deploy/iac-stack with predictor replicas (docs/distribution.md):
# `run --predictors 3 --replicas 2`, predictor-1 SIGKILLed at a random moment
# of the lockstep run and never restarted. The run must finish (exit 0, the
# launcher saying the regions live on), and `iac-tool export --runner-layout`
# of its recording must give iac-run's trace.csv and splits.csv byte for byte.
#   stack_replica_kill_test.sh BUILD_DIR [SEED]   (SEED picks the moment; default 7)
set -uo pipefail
BUILD=$1 SEED=${2:-7}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=equal_to_iac_run.sh
source "$ROOT/tests/integration/equal_to_iac_run.sh"
# The stack's Foxglove bridge on a port of its own (tests run in parallel).
export IAC_BRIDGE_PORT=$("$ROOT/tests/free-port")
work=$(mktemp -d)
# shellcheck source=test_domain.sh
source "$ROOT/tests/integration/test_domain.sh"
claim_domain 60 40
trap 'IAC_BUILD_DIR=$BUILD "$ROOT/deploy/iac-stack" down --out "$work/stack" --grace 2 >/dev/null 2>&1; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$work/run.log"; exit 1; }

IAC_BUILD_DIR=$BUILD "$ROOT/deploy/iac-stack" run --predictors 3 --replicas 2 --domain "$domain" \
  --set steps=30000 --set regions.split_threshold=100 --out "$work/stack" --no-dashboard --no-bridge >"$work/run.log" 2>&1 &
launcher=$!
for _ in $(seq 1 300); do grep -q "every service came up" "$work/run.log" && break; sleep 0.1; done
grep -q "every service came up" "$work/run.log" || fail "the stack did not come up"
# A moment of the run picked by the seed: 0.2 to 1.2 s after it came up.
sleep "$(awk -v s="$SEED" 'BEGIN { srand(s); printf "%.2f", 0.2 + rand() }')"
world=$(cat "$work/stack/pids/world_bridge.pid")
kill -0 "$world" 2>/dev/null || fail "the run ended before the kill"
kill -KILL "$(cat "$work/stack/pids/predictor-1.pid")"
echo "seed $SEED: predictor-1 killed"
for _ in $(seq 1 600); do kill -0 "$launcher" 2>/dev/null || break; sleep 0.1; done
wait "$launcher" || fail "iac-stack run exited with $?"
grep -q "predictor-1 ended during the run.*live on" "$work/run.log" || fail "the launcher did not say predictor-1 was lost"
expect_equal_to_iac_run "$BUILD" "$work/stack" "$work"
echo "ok: 30000 steps with predictor-1 killed equal iac-run ($(wc -l <"$work/ref/splits.csv") split lines)"
