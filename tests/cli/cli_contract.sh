#!/usr/bin/env bash
# The command-line contract of docs/cli.md, program by program: --help exits
# 0 and prints something; a bad flag exits 2 with "PROGRAM: error: ..." on
# stderr; a missing config or input file exits 2; the DDS programs take
# their --domain default from IAC_DOMAIN and refuse a bad one (exit 2) unless
# --domain is given. Nothing here joins a DDS domain or starts a stack.
#   tests/cli/cli_contract.sh BUILD_DIR
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=${1:?usage: cli_contract.sh BUILD_DIR}
BIN=$BUILD/services
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
missing=$work/no-such-file.json

# check WANT NAME CMD...: CMD exits WANT (within 30 s); prints ok or FAIL.
check() {
  local want=$1 name=$2
  shift 2
  timeout 30 "$@" >"$work/out" 2>"$work/err" </dev/null
  local got=$?
  if [[ $got == "$want" ]]; then
    echo "ok    $name: exit $got"
    return 0
  fi
  echo "FAIL  $name: exit $got, expected $want"
  sed -n '1,5s/^/        | /p' "$work/err"
  failures=$((failures + 1))
  return 1
}

# The output of the last check must match the extended regex.
stdout_has() {
  grep -Eq -- "$2" "$work/out" || { echo "FAIL  $1: stdout lacks /$2/"; failures=$((failures + 1)); }
}
stderr_has() {
  grep -Eq -- "$2" "$work/err" || {
    echo "FAIL  $1: stderr lacks /$2/"
    sed -n '1,3s/^/        | /p' "$work/err"
    failures=$((failures + 1))
  }
}

# help NAME CMD...: exit 0 and some text on stdout.
help() {
  local name=$1
  shift
  check 0 "$name --help" "$@" --help && stdout_has "$name --help" '[a-z]'
}

# bad_flag PROGRAM NAME CMD...: exit 2 and "PROGRAM: error: " on stderr.
bad_flag() {
  local prog=$1 name=$2
  shift 2
  check 2 "$name --no-such-flag" "$@" --no-such-flag && stderr_has "$name" "^$prog: error: "
}

# ---- the services and the robot example (ServiceMain)
# (and iac-dashboard, which keeps the same contract)
services=(iac-world-bridge iac-predictor iac-assessor iac-selector iac-recorder iac-robot-example iac-dashboard)
for s in "${services[@]}"; do
  exe=$BIN/$s
  help "$s" "$exe"
  bad_flag "$s" "$s" "$exe"
  check 2 "$s --config MISSING" "$exe" --config "$missing" && stderr_has "$s" "^$s: error: .*$missing"
  # IAC_DOMAIN is the --domain default, shown by --help ...
  check 0 "IAC_DOMAIN=77 $s --help" env IAC_DOMAIN=77 "$exe" --help &&
    stdout_has "$s" '--domain [A-Z]+=77 '
  # ... and a bad one is a usage error before anything starts.
  check 2 "IAC_DOMAIN=999 $s" env IAC_DOMAIN=999 "$exe" --set steps=0 &&
    stderr_has "$s" "^$s: error: IAC_DOMAIN"
done

check 2 "iac-dashboard --recording MISSING" "$BIN/iac-dashboard" --recording "$work/none.mcap" &&
  stderr_has iac-dashboard "^iac-dashboard: error: .*none.mcap"
check 2 "iac-dashboard --recording NOT-MCAP" "$BIN/iac-dashboard" --recording "$ROOT/README.md" --port 1 &&
  stderr_has iac-dashboard "^iac-dashboard: error: .*README.md"
check 2 "iac-dashboard --port 0" "$BIN/iac-dashboard" --port 0
# ---- the Foxglove bridge (ServiceMain too, in a folder of its own; docs/foxglove.md)
bridge=$BIN/foxglove_bridge/iac-foxglove-bridge
help iac-foxglove-bridge "$bridge"
bad_flag iac-foxglove-bridge iac-foxglove-bridge "$bridge"
check 2 "iac-foxglove-bridge --config MISSING" "$bridge" --config "$missing" &&
  stderr_has iac-foxglove-bridge "^iac-foxglove-bridge: error: .*$missing"
check 0 "IAC_DOMAIN=77 iac-foxglove-bridge --help" env IAC_DOMAIN=77 "$bridge" --help &&
  stdout_has iac-foxglove-bridge '--domain [A-Z]+=77 '
check 2 "iac-foxglove-bridge --client-queue 0" "$bridge" --client-queue 0 &&
  stderr_has iac-foxglove-bridge "^iac-foxglove-bridge: error: --client-queue"
check 2 "iac-foxglove-bridge --host nowhere" "$bridge" --host nowhere &&
  stderr_has iac-foxglove-bridge "^iac-foxglove-bridge: error: --host: 'nowhere'"

# ---- iac-tool and each subcommand
tool=$BIN/iac-tool
help iac-tool "$tool"
bad_flag iac-tool iac-tool "$tool"
check 2 "iac-tool (no subcommand)" "$tool" && stderr_has iac-tool '^iac-tool: error: '
for sub in info doctor cat echo top replay export list hz filter merge; do
  help "iac-tool $sub" "$tool" "$sub"
  bad_flag iac-tool "iac-tool $sub" "$tool" "$sub"
done
for args in "info" "doctor" "cat" "replay" "export --out $work/x" "export --runner-layout $work/x" \
  "filter -o $work/y.mcap" "merge -o $work/y.mcap"; do
  read -ra a <<<"$args"
  check 2 "iac-tool $args MISSING" "$tool" "${a[@]}" "$work/none.mcap" &&
    stderr_has "iac-tool $args" "^iac-tool: error: .*none.mcap"
done
check 2 "iac-tool export FILE (neither --out nor --runner-layout)" "$tool" export "$work/none.mcap"
for sub in echo top replay list hz; do
  check 0 "IAC_DOMAIN=77 iac-tool $sub --help" env IAC_DOMAIN=77 "$tool" "$sub" --help &&
    stdout_has "iac-tool $sub" '--domain [A-Z]+=77 '
done
check 0 "iac-tool top --help (IAC_DOMAIN unset)" env -u IAC_DOMAIN "$tool" top --help &&
  stdout_has "iac-tool top" '--domain [A-Z]+=0 '
check 2 "IAC_DOMAIN=x iac-tool echo" env IAC_DOMAIN=x "$tool" echo iac/transition --timeout 0.1 &&
  stderr_has "iac-tool echo" "^iac-tool: error: IAC_DOMAIN: 'x'"
# An explicit --domain wins over a bad IAC_DOMAIN: the topic is what is refused.
check 2 "IAC_DOMAIN=x iac-tool echo --domain 5" env IAC_DOMAIN=x "$tool" echo no/such_topic \
  --domain 5 && stderr_has "iac-tool echo" "unknown topic 'no/such_topic'"
# Subcommands that read files only ignore IAC_DOMAIN.
check 2 "IAC_DOMAIN=x iac-tool info MISSING" env IAC_DOMAIN=x "$tool" info "$work/none.mcap" &&
  stderr_has "iac-tool info" "none.mcap"

# ---- scripts
for s in stack-summary bench-all bench-report bench-stack bench-recorder bench-shards bench-failover bench-secure bench-soak experiment study-jobs fuzz; do
  help "deploy/$s" "$ROOT/deploy/$s"
  bad_flag "$s" "deploy/$s" "$ROOT/deploy/$s"
done
help deploy/function-lengths "$ROOT/deploy/function-lengths"
check 2 "deploy/function-lengths --no-such-flag" "$ROOT/deploy/function-lengths" --no-such-flag
help deploy/bootstrap.sh "$ROOT/deploy/bootstrap.sh"
bad_flag bootstrap.sh deploy/bootstrap.sh "$ROOT/deploy/bootstrap.sh"
check 2 "deploy/stack-summary DIR (no summary.env)" "$ROOT/deploy/stack-summary" "$work" &&
  stderr_has stack-summary "^stack-summary: error: .*summary.env"
check 2 "deploy/stack-summary (no DIR)" "$ROOT/deploy/stack-summary"
check 2 "deploy/bench-stack --steps x" "$ROOT/deploy/bench-stack" --steps x
check 2 "deploy/bench-recorder --repeat" "$ROOT/deploy/bench-recorder" --repeat
check 2 "deploy/bench-recorder --bin MISSING" "$ROOT/deploy/bench-recorder" --bin "$missing"
check 2 "deploy/bench-all --skip nothing" "$ROOT/deploy/bench-all" --skip nothing &&
  stderr_has bench-all "^bench-all: error: --skip takes"
check 2 "deploy/bench-report (no OUT)" "$ROOT/deploy/bench-report"
check 1 "deploy/bench-report EMPTY" "$ROOT/deploy/bench-report" "$work" &&
  stderr_has bench-report "^bench-report: error: .*run.json"
check 2 "deploy/bench-shards --predictors 0" "$ROOT/deploy/bench-shards" --predictors 0
check 2 "deploy/bench-failover --kills x" "$ROOT/deploy/bench-failover" --kills x
check 2 "deploy/bench-secure --steps x" "$ROOT/deploy/bench-secure" --steps x
check 2 "deploy/bench-soak --every 50000" "$ROOT/deploy/bench-soak" --every 50000 &&
  stderr_has bench-soak "^bench-soak: error: --every must be a multiple of 100000"
check 2 "deploy/fuzz --runs x" "$ROOT/deploy/fuzz" --runs x && stderr_has fuzz "^fuzz: error: --runs"
check 2 "deploy/fuzz --target no-such-target" "$ROOT/deploy/fuzz" --target no-such-target
check 2 "deploy/experiment (no command)" "$ROOT/deploy/experiment"
check 0 "deploy/experiment toy-room --help" "$ROOT/deploy/experiment" toy-room --help
check 2 "deploy/experiment toy-room --config MISSING" "$ROOT/deploy/experiment" toy-room \
  --config "$missing" && stderr_has experiment "^experiment: error: --config: .*$missing"
check 2 "deploy/experiment toy-room --out (no value)" "$ROOT/deploy/experiment" toy-room --out

py=$ROOT/services/experiments
help figures.py "$py/figures.py"
bad_flag figures.py figures.py "$py/figures.py"
check 2 "figures.py fig4 MISSING" "$py/figures.py" fig4 "$work/none" &&
  stderr_has figures.py '^figures.py: error: .*trace.csv'
check 2 "figures.py all MISSING.mcap" "$py/figures.py" all "$work/none.mcap"
help stack_check.py "$py/stack_check.py"
bad_flag stack_check.py stack_check.py "$py/stack_check.py" a b
check 2 "stack_check.py (no arguments)" "$py/stack_check.py"
mkdir -p "$work/stack"
check 2 "stack_check.py DIR DIR (no recording)" "$py/stack_check.py" "$work/stack" "$work/stack" &&
  stderr_has stack_check.py '^stack_check.py: error: no recording'

# ---- the runner, the experiment driver and the launcher
run=$BUILD/services/runner/iac-run
experiment=$BUILD/services/experiments/iac-experiment
help iac-run "$run"
bad_flag iac-run iac-run "$run"
check 2 "iac-run --config MISSING" "$run" --config "$missing" &&
  stderr_has iac-run "^iac-run: error: .*$missing"
help iac-experiment "$experiment"
bad_flag iac-experiment iac-experiment "$experiment"
help deploy/iac-stack "$ROOT/deploy/iac-stack"
bad_flag iac-stack deploy/iac-stack "$ROOT/deploy/iac-stack" up
check 2 "deploy/iac-stack (no subcommand)" "$ROOT/deploy/iac-stack"
check 2 "deploy/iac-stack up --domain 999" "$ROOT/deploy/iac-stack" up --domain 999 --dry-run
check 2 "deploy/iac-stack up --dashboard-port 0" "$ROOT/deploy/iac-stack" up --dashboard-port 0 --dry-run
check 2 "deploy/iac-stack up --replicas 3 --predictors 2" "$ROOT/deploy/iac-stack" up --predictors 2 --replicas 3 --dry-run
mkdir -p "$work/stack-dir"
check 2 "deploy/iac-stack restart (no name)" "$ROOT/deploy/iac-stack" restart --out "$work/stack-dir" &&
  stderr_has iac-stack "restart needs the name of a service"
check 2 "deploy/iac-stack restart NOT-A-SERVICE" "$ROOT/deploy/iac-stack" restart nope --out "$work/stack-dir" &&
  stderr_has iac-stack "no service 'nope'"
check 2 "deploy/iac-stack up --secure --pki MISSING" "$ROOT/deploy/iac-stack" up --secure --pki "$work/no-pki" --dry-run &&
  stderr_has iac-stack "deploy/pki init"
help deploy/pki "$ROOT/deploy/pki"
help "deploy/pki init" "$ROOT/deploy/pki" init
bad_flag pki "deploy/pki init" "$ROOT/deploy/pki" init --dir "$work/pki"
check 2 "deploy/pki (no subcommand)" "$ROOT/deploy/pki"
check 2 "deploy/pki add-identity x --role no-such-role" "$ROOT/deploy/pki" add-identity x --role no-such-role --dir "$work/pki" &&
  stderr_has pki "^pki: error: unknown role 'no-such-role'"
check 2 "deploy/pki add-robot 'bad name'" "$ROOT/deploy/pki" add-robot "bad name" --dir "$work/pki"
help deploy/iac-healthcheck "$ROOT/deploy/iac-healthcheck"
bad_flag iac-healthcheck deploy/iac-healthcheck "$ROOT/deploy/iac-healthcheck"
help deploy/runtime-packages "$ROOT/deploy/runtime-packages"
bad_flag runtime-packages deploy/runtime-packages "$ROOT/deploy/runtime-packages"
check 2 "deploy/runtime-packages (no argument)" "$ROOT/deploy/runtime-packages" &&
  stderr_has runtime-packages '^runtime-packages: error: no executable'
help "iac-tool status" "$tool" status
check 2 "iac-tool status --wait-for no-such-state" "$tool" status --wait-for no-such-state

if ((failures)); then
  echo "$failures check(s) failed"
  exit 1
fi
echo "every check passed"
