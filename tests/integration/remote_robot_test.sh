#!/usr/bin/env bash
# Tests that a robot on another host runs a whole experiment with the stack:
# two network namespaces joined by a veth pair that this test creates and
# removes; the robot (iac-robot-example) in one, the predictor, assessor,
# selector and recorder in the other, each side with the remote Cyclone
# template filled in for its veth (no loopback between them, no multicast).
# The run must make every step and the same splits as the in-process run of
# its seed. With SECURE=1, every participant runs with DDS Security
# (docs/security.md): the stack's services as their identities of deploy/pki
# init, the robot as robot-1, whose key and request are made on the robot's
# side and signed by the CA's (deploy/pki request, add-robot --csr). With
# LAUNCHER=1, the stack's side is `deploy/iac-stack run --robot external
# --dds-config` (docs/robots.md): the launcher waits for the robot and says
# so, and the robot is started with the flags it printed, its own XML in
# place of the stack's (both together: the launcher's --secure).
#   [SECURE=1] [LAUNCHER=1] remote_robot_test.sh BIN_DIR RUNNER TEMPLATE
# Exit 77 (skipped) when network namespaces cannot be made here (not root).
set -uo pipefail
BIN=$1 RUNNER=$2 TEMPLATE=$3
SECURE=${SECURE:-0}
LAUNCHER=${LAUNCHER:-0}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PKI_TOOL=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/deploy/pki
STEPS=${STEPS:-600}
SEED=7
tag=$$
ns_stack=iacS$tag ns_robot=iacR$tag
veth_stack=vS$tag veth_robot=vR$tag
# Addresses exist only inside the two namespaces made here.
ip_stack=10.213.$((tag % 250)).1 ip_robot=10.213.$((tag % 250)).2
work=$(mktemp -d)
domain=$((150 + tag % 80))
pids=()

cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  ip netns del "$ns_stack" 2>/dev/null
  ip netns del "$ns_robot" 2>/dev/null
  ip link del "$veth_stack" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT

if [[ $(id -u) -ne 0 ]] || ! ip netns add "$ns_stack" 2>/dev/null; then
  echo "SKIP: cannot create network namespaces here (needs root and iproute2)"
  exit 77
fi
ip netns add "$ns_robot" || exit 1
ip link add "$veth_stack" type veth peer name "$veth_robot" || exit 1
ip link set "$veth_stack" netns "$ns_stack"
ip link set "$veth_robot" netns "$ns_robot"
ip -n "$ns_stack" addr add "$ip_stack/24" dev "$veth_stack"
ip -n "$ns_robot" addr add "$ip_robot/24" dev "$veth_robot"
for ns in "$ns_stack" "$ns_robot"; do ip -n "$ns" link set lo up; done
ip -n "$ns_stack" link set "$veth_stack" up
ip -n "$ns_robot" link set "$veth_robot" up

peers="<Peer address=\"$ip_stack\"/><Peer address=\"$ip_robot\"/>"
sed -e "s/@INTERFACE@/$veth_stack/" -e "s|@PEERS@|$peers|" "$TEMPLATE" > "$work/stack.xml"
sed -e "s/@INTERFACE@/$veth_robot/" -e "s|@PEERS@|$peers|" "$TEMPLATE" > "$work/robot.xml"

# With SECURE=1: the PKI, the robot's half made apart ("on the robot").
identity() { ((SECURE)) && printf ',%s' "$1/identities/$2/security.xml"; }
if ((SECURE)); then
  { "$PKI_TOOL" init --dir "$work/pki" &&
    "$PKI_TOOL" request robot-1 --dir "$work/robot-pki" &&
    "$PKI_TOOL" add-robot robot-1 --csr "$work/robot-pki/identities/robot-1/request.csr" --dir "$work/pki" &&
    cp "$work/pki/ca/ca.cert.pem" "$work/robot-pki/ca/" &&
    cp "$work/pki/governance.p7s" "$work/robot-pki/" &&
    cp "$work/pki/identities/robot-1/"{cert.pem,permissions.p7s} "$work/robot-pki/identities/robot-1/" &&
    "$PKI_TOOL" verify --dir "$work/robot-pki"; } >"$work/pki.log" 2>&1 ||
    { echo "FAIL: deploy/pki"; cat "$work/pki.log"; exit 1; }
fi

# LAUNCHER=1: the stack through deploy/iac-stack in its namespace; once it
# says it waits for a robot, the robot with the flags it printed (its own
# XML for --dds-config). The recording is then the launcher's MCAP file.
launch_stack_and_robot() {
  local i flags=() secure=()
  ((SECURE)) && secure=(--secure --pki "$work/pki")
  ip netns exec "$ns_stack" env IAC_BUILD_DIR="$(dirname "$BIN")" "$ROOT/deploy/iac-stack" run \
    --robot external --dds-config "$work/stack.xml" --robot-timeout 40 --no-dashboard --no-bridge --domain "$domain" \
    --run-id remote --set steps="$STEPS" --set seed="$SEED" --out "$work/stack" "${secure[@]}" \
    >"$work/launcher.log" 2>&1 &
  launcher_pid=$!
  pids+=("$launcher_pid")
  for i in $(seq 1 300); do
    grep -q "start it with these flags" "$work/launcher.log" && break
    sleep 0.1
  done
  read -r -a flags <<<"$(sed -n 's/.*start it with these flags: ROBOT-PROGRAM //p' "$work/launcher.log")"
  ((${#flags[@]})) || { echo "FAIL: iac-stack did not say it waits for the robot"; cat "$work/launcher.log"; exit 1; }
  for i in "${!flags[@]}"; do
    [[ "${flags[i]}" == --dds-config ]] && flags[i + 1]=$work/robot.xml$(identity "$work/robot-pki" robot-1)
  done
  CYCLONEDDS_URI=file://$work/robot.xml ip netns exec "$ns_robot" "$BIN/iac-robot-example" "${flags[@]}" \
    >"$work/robot.log" 2>&1 &
  robot_pid=$!
  pids+=("$robot_pid")
}

common=(--domain "$domain" --run-id remote --set steps="$STEPS" --set seed="$SEED"
        --stack world_bridge,predictor,assessor,selector,recorder)
start() {  # start NS XML LOG BINARY ARGS...
  local ns=$1 xml=$2 log=$3
  shift 3
  CYCLONEDDS_URI=file://${xml//,/,file://} ip netns exec "$ns" "$@" --dds-config "$xml" "${common[@]}" \
    >"$work/$log.log" 2>&1 &
  pids+=($!)
}
if ((LAUNCHER)); then
  launch_stack_and_robot
else
  start "$ns_stack" "$work/stack.xml$(identity "$work/pki" recorder)" recorder "$BIN/iac-recorder" --out "$work/rec.jsonl"
  start "$ns_stack" "$work/stack.xml$(identity "$work/pki" predictor)" predictor "$BIN/iac-predictor"
  start "$ns_stack" "$work/stack.xml$(identity "$work/pki" assessor)" assessor "$BIN/iac-assessor"
  start "$ns_stack" "$work/stack.xml$(identity "$work/pki" selector)" selector "$BIN/iac-selector"
  start "$ns_robot" "$work/robot.xml$(identity "$work/robot-pki" robot-1)" robot "$BIN/iac-robot-example"
  robot_pid=${pids[-1]}
fi

# Bounded wait for the robot to finish its steps.
for _ in $(seq 1 600); do
  kill -0 "$robot_pid" 2>/dev/null || break
  sleep 0.1
done
if kill -0 "$robot_pid" 2>/dev/null; then
  echo "FAIL: the robot did not finish $STEPS steps in 60 s"
  tail -n 20 "$work"/*.log
  exit 1
fi
wait "$robot_pid"
rc=$?
[[ $rc -eq 0 ]] || { echo "FAIL: the robot exited with $rc"; tail -n 20 "$work"/*.log; exit 1; }
if ((LAUNCHER)); then
  for _ in $(seq 1 300); do
    kill -0 "$launcher_pid" 2>/dev/null || break
    sleep 0.1
  done
  wait "$launcher_pid" || { echo "FAIL: iac-stack run --robot external exited with $?"; tail -n 30 "$work/launcher.log"; exit 1; }
  grep -q "a robot appeared on domain $domain" "$work/launcher.log" || { echo "FAIL: no 'a robot appeared'"; exit 1; }
  "$BIN/iac-tool" cat "$work/stack/remote.mcap" >"$work/rec.jsonl" || { echo "FAIL: iac-tool cat"; exit 1; }
fi
# Let the recorder drain, then stop everything.
for _ in $(seq 1 100); do
  alive=0
  for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
  [[ $alive -eq 0 ]] && break
  sleep 0.1
done

"$RUNNER" --steps "$STEPS" --seed "$SEED" --out "$work/inproc" -q >/dev/null 2>&1 || {
  echo "FAIL: the in-process run failed"; exit 1; }

/usr/bin/python3 - "$work/rec.jsonl" "$work/inproc/splits.csv" "$STEPS" <<'PY'
import csv, json, sys
rec, splits_csv, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
transitions, splits = set(), []
for line in open(rec):
    m = json.loads(line)
    if m["topic"] == "iac/transition":
        transitions.add(m["sample"]["step"])
    elif m["topic"] == "iac/region_split":
        s = m["sample"]
        splits.append((s["step"], s["region"], s["left"], s["right"], s["dim"], s["cut"]))
want = [(int(r["step"]), int(r["parent"]), int(r["left"]), int(r["right"]), int(r["dim"]), float(r["cut"]))
        for r in csv.DictReader(open(splits_csv))]
ok = True
if transitions != set(range(steps)):
    print(f"FAIL: {len(transitions)} of {steps} transitions recorded"); ok = False
if sorted(splits) != want:
    print(f"FAIL: splits differ from the in-process run: {len(splits)} vs {len(want)}")
    print("  remote:", sorted(splits)[:5]); print("  inproc:", want[:5]); ok = False
print(f"remote robot: {len(transitions)} steps, {len(splits)} splits, same as in process: {ok}")
sys.exit(0 if ok else 1)
PY
