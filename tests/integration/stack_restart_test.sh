#!/usr/bin/env bash
# deploy/iac-stack restart (docs/distribution.md, "Restart from the
# recording"): `up` a lockstep run, SIGKILL a service at a random moment and
# `restart` it, once or several times; the run must finish (every service
# exit 0) and `iac-tool export --runner-layout` of its recording must give
# iac-run's trace.csv and splits.csv byte for byte.
#   stack_restart_test.sh BUILD_DIR [SERVICE|chaos] [SEED]
#     SERVICE: predictor (default), world_bridge, assessor or selector, killed
#     once (the predictor with a snapshot every 1000 steps, killed after three,
#     the newer one then truncated: the restart names it and loads the
#     older one, docs/distribution.md "Snapshots"); shard: 3 predictor instances, one region each (R = 1), the one
#     the seed picks killed once; chaos: five kills, each of a service the
#     seed picks among those four, the next one once the last restart has
#     recovered. SEED picks the moments (and the services; default 5).
set -uo pipefail
BUILD=$1 MODE=${2:-predictor} SEED=${3:-5}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=equal_to_iac_run.sh
source "$ROOT/tests/integration/equal_to_iac_run.sh"
# The stack's Foxglove bridge on a port of its own (tests run in parallel).
export IAC_BRIDGE_PORT=$("$ROOT/tests/free-port")
STACK=("$ROOT/deploy/iac-stack")
work=$(mktemp -d)
# shellcheck source=test_domain.sh
source "$ROOT/tests/integration/test_domain.sh"
claim_domain 20 40
export IAC_BUILD_DIR=$BUILD
trap '"${STACK[@]}" down --out "$work/stack" --grace 2 >/dev/null 2>&1; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; tail -n 12 "$work"/stack/logs/*.log; exit 1; }
rc_of() { cat "$work/stack/rc/$1" 2>/dev/null; }
steps=40000
kills=("$MODE")
services=(world_bridge predictor assessor selector recorder)
up_args=()
[[ "$MODE" == predictor ]] && up_args=(--snapshot-every 1000)
if [[ "$MODE" == shard ]]; then
  kills=("predictor-$((1 + SEED % 3))")
  services=(world_bridge predictor-1 predictor-2 predictor-3 assessor selector recorder)
  up_args=(--predictors 3)
fi
if [[ "$MODE" == chaos ]]; then
  steps=30000
  read -r -a kills < <(awk -v s="$SEED" 'BEGIN { srand(s); split("world_bridge predictor assessor selector", r, " ");
    for (i = 0; i < 5; i++) printf "%s ", r[1 + int(rand() * 4)] }')
fi
# The pause before each kill, 0.1 to 0.6 s, picked by the seed.
read -r -a pauses < <(awk -v s="$SEED" 'BEGIN { srand(s + 1); for (i = 0; i < 5; i++) printf "%.2f ", 0.1 + rand() / 2 }')

# The predictor: three snapshots written, then some 300 steps more (at the
# rate between the last two), more than the 64 the restart publishes again and
# must relearn: the newest snapshot is then one it may load, and is refused
# only as damaged; and far from the next snapshot, 1000 steps on.
written() { grep "snapshot before step [0-9]* written" "$work/stack/logs/predictor.log"; }
wait_snapshots() {
  local pause n
  for _ in $(seq 1 300); do (($(written | wc -l) >= 2)) && break; sleep 0.1; done
  n=$(written | wc -l)  # and one more, so that the pause starts at a write
  for _ in $(seq 1 1500); do (($(written | wc -l) > n)) && break; sleep 0.02; done
  pause=$(written | tail -2 | sed 's/^\[\([0-9:.]*\)\].*/\1/' |
    awk -F: '{ t[NR] = $1 * 3600 + $2 * 60 + $3 } END { printf "%.3f", (t[2] - t[1]) * 300 / 1000 }')
  sleep "$pause"
}
damage_newest_snapshot() {
  local all
  mapfile -t all < <(ls "$work/stack/snapshots/predictor"/snapshot-*.iacsnap 2>/dev/null | sort -r)
  ((${#all[@]} == 2)) || fail "the predictor kept ${#all[@]} snapshots, not 2: ${all[*]}"
  truncate -s 100 "${all[0]}"
  damaged=${all[0]}
  older=$(basename "${all[1]}" .iacsnap)
  older=$((10#${older#snapshot-}))
  echo "  truncated ${damaged##*/}; the restart must load the one before step $older"
}

"${STACK[@]}" up "${up_args[@]}" --domain "$domain" --set steps=$steps --set regions.split_threshold=100 \
  --out "$work/stack" --no-dashboard --no-bridge >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "the stack did not come up"; }
for i in "${!kills[@]}"; do
  s=${kills[i]}
  sleep "${pauses[i]}"
  [[ "$MODE" == predictor ]] && wait_snapshots
  [[ -z "$(rc_of world_bridge)" ]] || fail "the run ended before kill $((i + 1)) of ${#kills[@]}"
  recovered=$(grep -c "recovered from\|resuming the run at step" "$work/stack/logs/$s.log")
  kill -KILL "$(cat "$work/stack/pids/$s.pid")"
  echo "seed $SEED: kill $((i + 1)): $s"
  [[ "$MODE" == predictor ]] && damage_newest_snapshot
  "${STACK[@]}" restart "$s" --out "$work/stack" >"$work/restart.log" 2>&1 ||
    { cat "$work/restart.log"; fail "restart $s exited with $?"; }
  # The next kill once this one has recovered (the selector: resumed).
  for _ in $(seq 1 300); do
    (($(grep -c "recovered from\|resuming the run at step" "$work/stack/logs/$s.log") > recovered)) && break
    sleep 0.1
  done
done
for _ in $(seq 1 1800); do [[ -n "$(rc_of recorder)" ]] && break; sleep 0.1; done
for s in "${services[@]}"; do
  [[ "$(rc_of "$s")" == 0 ]] || fail "$s ended with '$(rc_of "$s")' (empty: still running after 180 s)"
done
for s in "${kills[@]}"; do
  [[ "$(grep -c '^# restarted' "$work/stack/logs/$s.log")" -ge 1 ]] || fail "$s was not restarted"
  [[ "$s" == selector ]] || grep -q "recovered from .* equal" "$work/stack/logs/$s.log" ||
    fail "the $s did not say it recovered"
done
# A restarted world bridge sends its last 64 transitions again; the
# predictor drops the equal copies without refusing them.
if grep -h "refused iac/transition" "$work"/stack/logs/predictor*.log; then
  fail "a predictor refused a restarted world bridge's copy of a transition"
fi
if [[ "$MODE" == predictor ]]; then
  grep -q "snapshot not used: $damaged: truncated" "$work/stack/logs/predictor.log" ||
    fail "the restart did not name the truncated snapshot $damaged"
  grep -q "recovered from .* equal the recorded ones, from the snapshot before step $older;" \
    "$work/stack/logs/predictor.log" || fail "the restart did not recover from the snapshot before step $older"
fi
expect_equal_to_iac_run "$BUILD" "$work/stack" "$work"
echo "ok: $steps steps with ${kills[*]} killed and restarted equal iac-run"
grep -ho "recovered from [^ ]* in [0-9.]* s: [a-z]* [0-9]* [a-z]*\(, [0-9]* errors equal\)\?" \
  "$work"/stack/logs/*.log | sed 's/from [^ ]* //; s/^/  /'
exit 0
