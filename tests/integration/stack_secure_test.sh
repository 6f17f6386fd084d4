#!/usr/bin/env bash
# deploy/iac-stack run --secure (DDS Security, docs/security.md) on a PKI made
# here by deploy/pki. While the lockstep run goes on, two participants try to
# reach it (security_probe): one without a certificate must match nobody; one
# with a valid robot certificate (made the way docs/security.md gives a remote
# robot its certificate), whose permissions lack MotorCommand publish,
# must be refused a MotorCommand writer (and still read the commands). The run
# must then equal iac-run's byte for byte (trace.csv and splits.csv of
# `iac-tool export --runner-layout`), with exactly one command per step.
#   stack_secure_test.sh BUILD_DIR PROBE
# Exit 77 (skipped) without openssl or Cyclone's security plugins.
set -uo pipefail
BUILD=$1 PROBE=$2
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
XML=$ROOT/deploy/cyclonedds-loopback.xml
# Fewer in a sanitizer build (Debug, ASan): its secure run is some eight
# times slower, so 15,000 steps still outlast the probes.
DEFAULT_STEPS=40000
grep -q '^IAC_SANITIZE:STRING=.' "$BUILD/CMakeCache.txt" 2>/dev/null && DEFAULT_STEPS=15000
STEPS=${STEPS:-$DEFAULT_STEPS}
command -v openssl >/dev/null || { echo "SKIP: openssl is not installed"; exit 77; }
compgen -G "/usr/lib/*/libddsc0debian/libdds_security_auth.so" >/dev/null ||
  { echo "SKIP: no Cyclone DDS security plugins (libddsc0debian)"; exit 77; }
work=$(mktemp -d)
# A domain of its own in [40, 60), claimed with the lock files of
# tests/integration/stack.cc's TestDomain(), held until this script ends.
domain=""
for i in $(seq 0 19); do
  d=$((40 + ($$ + i) % 20))
  exec {lock}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
  if flock -n "$lock"; then domain=$d; break; fi
  exec {lock}>&-
done
[[ -n "$domain" ]] || { echo "FAIL: no free DDS domain in [40, 60)"; exit 1; }
stack() { IAC_BUILD_DIR=$BUILD "$ROOT/deploy/iac-stack" "$@"; }
trap 'stack down --out "$work/stack" --grace 2 >/dev/null 2>&1; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$work/run.log"; exit 1; }

"$ROOT/deploy/pki" init --dir "$work/pki" >/dev/null || fail "deploy/pki init"
# The robot's way (docs/security.md): its key and request made on "the robot"
# ($work/robot), signed by the CA, the four files copied back.
pki() { "$ROOT/deploy/pki" "$@" >>"$work/pki.log" 2>&1 || fail "deploy/pki $*: $(tail -n 3 "$work/pki.log")"; }
pki request intruder-bot --dir "$work/robot"
pki add-robot intruder-bot --csr "$work/robot/identities/intruder-bot/request.csr" --dir "$work/pki"
[[ ! -e "$work/pki/identities/intruder-bot/key.pem" ]] || fail "add-robot --csr made a key on the CA's side"
cp "$work/pki/ca/ca.cert.pem" "$work/robot/ca/"
cp "$work/pki/governance.p7s" "$work/robot/"
cp "$work/pki/identities/intruder-bot/"{cert.pem,permissions.p7s} "$work/robot/identities/intruder-bot/"
pki verify --dir "$work/robot"
stack run --secure --pki "$work/pki" --domain "$domain" --run-id secure --set steps="$STEPS" \
  --out "$work/stack" >"$work/run.log" 2>&1 &
launcher=$!
for _ in $(seq 1 600); do grep -q "every service came up" "$work/run.log" && break; sleep 0.1; done
grep -q "every service came up" "$work/run.log" || fail "the secure stack did not come up"
grep -q "DDS Security with $work/pki" "$work/run.log" || fail "the launcher did not say it runs secure"
grep -q -- "--dds-config $XML,$work/pki/identities/selector/security.xml" "$work/stack/logs/selector.log" ||
  fail "the selector was not given the loopback XML and its identity"
world=$(cat "$work/stack/pids/world_bridge.pid")

# The probes and iac-tool status all at once, while the run goes on:
# without a certificate status hears no service; as the monitor, all five.
tool=$BUILD/services/iac-tool
"$PROBE" unauthenticated --domain "$domain" --dds-config "$XML" --seconds 3 >"$work/plain.out" 2>&1 &
plain=$!
"$tool" status --domain "$domain" --dds-config "$XML" --listen 2 >"$work/status-plain.out" 2>/dev/null &
status_plain=$!
"$tool" status --domain "$domain" --dds-config "$XML,$work/pki/identities/monitor/security.xml" \
  --service world_bridge,predictor,assessor,selector,recorder --listen 6 >"$work/status-monitor.out" 2>"$work/status-monitor.err" &
status_monitor=$!
"$PROBE" no-motor --domain "$domain" --seconds 5 \
  --dds-config "$XML,$work/robot/identities/intruder-bot/security.xml" >"$work/intruder.out" 2>&1
intruder_rc=$?
wait "$plain"
plain_rc=$?
wait "$status_plain" "$status_monitor"
cat "$work/plain.out" "$work/intruder.out"
((plain_rc == 0)) || fail "a participant without a certificate reached the stack"
((intruder_rc == 0)) || fail "the robot identity without MotorCommand permission"
heard=$(tail -n +2 "$work/status-plain.out" | grep -c .)
((heard == 0)) || fail "iac-tool status without a certificate heard $heard service(s)"
heard=$(tail -n +2 "$work/status-monitor.out" | grep -c .)
((heard == 5)) || fail "iac-tool status as the monitor heard $heard service(s), not 5: $(cat "$work/status-monitor.err")"
kill -0 "$world" 2>/dev/null || fail "the run ended before the probes did (raise STEPS=$STEPS)"

for _ in $(seq 1 1200); do kill -0 "$launcher" 2>/dev/null || break; sleep 0.1; done
wait "$launcher" || fail "iac-stack run --secure exited with $?"
rec=$work/stack/secure.mcap
commands=$("$tool" info "$rec" --json |
  python3 -c 'import json,sys; print(sum(t["count"] for t in json.load(sys.stdin)["topics"] if t["topic"] == "iac/motor_command"))')
[[ "$commands" == "$STEPS" ]] || fail "the recording holds $commands motor commands for $STEPS steps"
"$tool" export "$rec" --runner-layout "$work/export" >/dev/null 2>&1 || fail "export"
"$BUILD/services/runner/iac-run" --config "$work/stack/experiment.json" --out "$work/ref" -q >/dev/null 2>&1 ||
  fail "iac-run"
for f in trace.csv splits.csv; do
  cmp -s "$work/export/$f" "$work/ref/$f" || fail "$f differs from iac-run's: $(diff "$work/export/$f" "$work/ref/$f" | head -4)"
done
echo "ok: $STEPS secure steps equal iac-run ($(($(wc -l <"$work/ref/splits.csv") - 1)) splits); $(grep -o '[0-9.]*s$' <<<"$(grep 'finished at step' "$work/run.log")" || true)"
