#!/usr/bin/env bash
# Predictors on three hosts (docs/distribution.md): four network namespaces
# that this test creates and removes, joined by veth pairs to a bridge in a
# fifth. predictor-1, -2 and -3 (two replicas a region) run one in each of
# three namespaces; the world bridge, assessor, selector and recorder in the
# fourth. Each side has the remote Cyclone template filled in for its veth
# (unicast discovery, no loopback between them).
#   1. The lockstep run equals iac-run of the same config: `iac-tool export
#      --runner-layout` of the recording gives iac-run's trace.csv and
#      splits.csv byte for byte.
#   2. A second run, in which predictor-3's link is cut half a second after
#      the run began: the run still finishes, and again equals iac-run.
#   shard_hosts_test.sh BIN_DIR TOOL RUNNER TEMPLATE
# Exit 77 (skipped) when network namespaces cannot be made here (not root).
set -uo pipefail
BIN=$1 TOOL=$2 RUNNER=$3 TEMPLATE=$4
STEPS=${STEPS:-3000}
tag=$$
net=10.214.$((tag % 250))
sw=iacW$tag
hosts=(iacH0$tag iacH1$tag iacH2$tag iacH3$tag)
work=$(mktemp -d)
domain=$((150 + tag % 80))
pids=()

cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  for ns in "${hosts[@]}" "$sw"; do ip netns del "$ns" 2>/dev/null; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  tail -n 15 "$work"/*/*.log 2>/dev/null
  exit 1
}

if [[ $(id -u) -ne 0 ]] || ! ip netns add "$sw" 2>/dev/null; then
  echo "SKIP: cannot create network namespaces here (needs root and iproute2)"
  exit 77
fi
ip -n "$sw" link add br0 type bridge && ip -n "$sw" link set br0 up || exit 1
peers=""
for i in 0 1 2 3; do
  ns=${hosts[i]}
  ip netns add "$ns" || exit 1
  ip link add "h$i$tag" netns "$ns" type veth peer name "s$i$tag" netns "$sw" || exit 1
  ip -n "$sw" link set "s$i$tag" master br0 up
  ip -n "$ns" addr add "$net.$((i + 1))/24" dev "h$i$tag"
  ip -n "$ns" link set lo up
  ip -n "$ns" link set "h$i$tag" up
  peers+="<Peer address=\"$net.$((i + 1))\"/>"
done
for i in 0 1 2 3; do
  sed -e "s/@INTERFACE@/h$i$tag/" -e "s|@PEERS@|$peers|" "$TEMPLATE" >"$work/host$i.xml"
done
"$RUNNER" --print-config --set steps="$STEPS" --set seed=5 --set regions.split_threshold=80 \
  >"$work/experiment.json" || exit 1
"$RUNNER" --config "$work/experiment.json" --out "$work/ref" -q >/dev/null 2>&1 || fail "iac-run"

# run NAME [CUT]: one lockstep run; with CUT=1, predictor-3's link goes
# down half a second after the world began the run.
run() {
  local name=$1 cut=${2:-0} d=$work/$1 i
  mkdir -p "$d"
  pids=()
  local common=(--config "$work/experiment.json" --domain "$domain" --run-id "$name" --predictors 3
                --stack world_bridge,predictor,assessor,selector,recorder --linger 0.5)
  start() {  # start HOST LOG BINARY ARGS...
    local h=$1 log=$2
    shift 2
    CYCLONEDDS_URI=file://$work/host$h.xml ip netns exec "${hosts[h]}" "$@" \
      --dds-config "$work/host$h.xml" "${common[@]}" >"$d/$log.log" 2>&1 &
    pids+=($!)
  }
  start 0 recorder "$BIN/iac-recorder" --out "$d/rec.mcap"
  for i in 1 2 3; do start "$i" "predictor-$i" "$BIN/iac-predictor" --shard "$i" --replicas 2; done
  start 0 assessor "$BIN/iac-assessor"
  start 0 selector "$BIN/iac-selector"
  start 0 world "$BIN/iac-world-bridge"
  local world=${pids[-1]} recorder=${pids[0]} cut_done=0
  for _ in $(seq 1 1200); do  # 120 s at most
    kill -0 "$recorder" 2>/dev/null || break
    if ((cut && !cut_done)) && grep -q "starting the run" "$d/world.log"; then
      sleep 0.5
      kill -0 "$world" 2>/dev/null || fail "$name: the run ended before the cut"
      ip -n "${hosts[3]}" link set "h3$tag" down
      cut_done=1
      echo "$name: predictor-3's link cut"
    fi
    sleep 0.1
  done
  kill -0 "$recorder" 2>/dev/null && fail "$name: the run did not finish in 120 s"
  wait "$world" || fail "$name: the world bridge exited with $?"
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  "$TOOL" export "$d/rec.mcap" --runner-layout "$d/export" >"$d/export.log" 2>&1 ||
    fail "$name: export: $(cat "$d/export.log")"
  for f in trace.csv splits.csv; do
    cmp -s "$d/export/$f" "$work/ref/$f" ||
      fail "$name: $f differs from iac-run's: $(diff "$d/export/$f" "$work/ref/$f" | head -4)"
  done
  echo "ok: $name: $STEPS steps on 3 predictor hosts equal iac-run ($(wc -l <"$work/ref/splits.csv") split lines)"
}

run hosts
ip -n "${hosts[3]}" link set "h3$tag" up
run cut 1
