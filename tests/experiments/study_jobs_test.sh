#!/usr/bin/env bash
# The study as a job list (docs/experiments.md, "The study on many
# machines"): a small study run by the built-in runner, then written with
# deploy/study-jobs write, run through GNU parallel (MODE parallel, over
# --sshlogin 2/:, this machine) or as an array job of a one-node Slurm the
# test starts on 127.0.0.1 (MODE slurm), and collected; study.md and
# study.json must equal the built-in runner's byte for byte, but for the
# timing lines (Wall time, cpu_seconds, wall_seconds: measurements). MODE
# parallel also checks that collect refuses a missing or a different result,
# naming it. SKIP (77) when parallel, or Slurm and munge, are missing or the
# daemons do not start here (the reason printed). About 2 s (parallel) and
# 12 s (slurm) here; 13 s and 16 s under ASan.
#   study_jobs_test.sh IAC-EXPERIMENT ROOT parallel|slurm
set -euo pipefail
exe=$1 root=$2 mode=$3
tmp=$(mktemp -d)
daemons=()
cleanup() {  # stops the daemons this test started (by their pids), then removes $tmp
  local p i
  if ((${#daemons[@]})); then
    # Only ever our own controller's jobs: never a real cluster's.
    if [[ ${SLURM_CONF:-} == "$tmp/slurm/slurm.conf" ]]; then
      scancel --quiet --full "--user=$(id -un)" 2>/dev/null || true
    fi
    for p in "${daemons[@]}"; do kill "$p" 2>/dev/null || true; done
    for ((i = 0; i < 50; ++i)); do
      kill -0 "${daemons[@]}" 2>/dev/null || break
      sleep 0.1
    done
    for p in "${daemons[@]}"; do kill -9 "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
export IAC_BUILD_DIR=$(cd "$(dirname "$exe")/../.." && pwd)

# --only "=0.6": eps=0.6 (toy room and playground) and the toy room's
# unlearnable share 0.65 under the paper's algorithm and under the toy-shift
# preset: 7 batches (the 3 toy-room batches, RANDOM beside each, no two of
# those alike, and eps=0.6's playground batch), 2 seeds each.
opts=(--toy-runs 2 --toy-steps 1000 --playground-runs 2 --playground-steps 1000 --only "=0.6")
"$exe" study "${opts[@]}" -j 1 -o "$tmp/builtin" >/dev/null 2>"$tmp/builtin.err"

# Strips the timing lines; fails unless both files have the same ones.
strip() { grep -v -E '^Wall time: [0-9.e+-]+ s$|^ *"(cpu|wall)_seconds": [0-9.e+-]+,?$' "$1"; }
same_tables() {
  local a=$1 b=$2 f
  for f in study.md study.json; do
    [[ -s "$b/$f" ]] || fail "collect wrote no $f"
    cmp <(strip "$a/$f") <(strip "$b/$f") || fail "$f differs from the built-in runner's"
    [[ $(($(wc -l <"$a/$f") - $(strip "$a/$f" | wc -l))) -eq \
       $(($(wc -l <"$b/$f") - $(strip "$b/$f" | wc -l))) ]] || fail "$f: other timing lines"
  done
  grep -q "| epsilon | eps=0.6 |" "$b/study.md" || fail "study.md lacks eps=0.6"
  grep -q "toy-shift, unlearnable share=0.65" "$b/study.md" || fail "study.md lacks share 0.65"
}

# Slurm on this machine alone: munged, slurmctld and slurmd on 127.0.0.1 and
# ports of their own, everything under $tmp/slurm.
start_slurm() {
  local d=$tmp/slurm u p1 p2 i
  for x in sbatch scancel sinfo slurmctld slurmd munged mungekey; do
    command -v "$x" >/dev/null || skip "no $x (Debian: slurm-wlm, munge)"
  done
  mkdir -p "$d"/{munge,state,spool,log}
  chmod 711 "$d/munge"
  u=$(id -un) p1=$("$root/tests/free-port") p2=$("$root/tests/free-port")
  mungekey -c -k "$d/munge/munge.key" || skip "mungekey cannot make a key"
  # Each daemon in the foreground as a child of this script: its pid is known at once.
  munged -F -f --key-file="$d/munge/munge.key" --socket="$d/munge/socket" \
    --pid-file="$d/munge/munged.pid" --log-file="$d/log/munged.log" --seed-file="$d/munge/seed" \
    >"$d/log/munged.out" 2>&1 &
  daemons+=($!)
  for ((i = 0; i < 50; ++i)); do
    [[ -S "$d/munge/socket" ]] && break
    sleep 0.1
  done
  [[ -S "$d/munge/socket" ]] || skip "munged does not start here: $(tail -n 2 "$d/log/munged.log")"
  sed -e "s|@D@|$d|g" -e "s|@U@|$u|g" -e "s|@P1@|$p1|g" -e "s|@P2@|$p2|g" >"$d/slurm.conf" <<'C'
ClusterName=iactest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=@P1@
SlurmdPort=@P2@
SlurmUser=@U@
SlurmdUser=@U@
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=@D@/munge/socket
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
StateSaveLocation=@D@/state
SlurmdSpoolDir=@D@/spool
SlurmctldPidFile=@D@/slurmctld.pid
SlurmdPidFile=@D@/slurmd.pid
SlurmctldLogFile=@D@/log/slurmctld.log
SlurmdLogFile=@D@/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MailProg=/bin/true
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=5 State=UP
C
  export SLURM_CONF=$d/slurm.conf
  slurmctld -D -f "$SLURM_CONF" >"$d/log/slurmctld.out" 2>&1 &
  daemons+=($!)
  slurmd -D -f "$SLURM_CONF" -N localhost >"$d/log/slurmd.out" 2>&1 &
  daemons+=($!)
  for ((i = 0; i < 40; ++i)); do
    [[ $(sinfo -h -o %t 2>/dev/null) == idle ]] && return 0
    sleep 0.5
  done
  skip "the one-node Slurm is not idle after 20 s: $(sinfo -h 2>&1 | head -n 1);" \
    "$(tail -n 1 "$d/log/slurmctld.log" "$d/log/slurmd.log" 2>&1 | tr '\n' ' ')"
}

jobs=$tmp/jobs
if [[ $mode == parallel ]]; then
  command -v parallel >/dev/null || skip "no GNU parallel (Debian: parallel)"
  export PARALLEL_HOME=$tmp/parallel-home
  "$root/deploy/study-jobs" write "$jobs" -- "${opts[@]}" 2>/dev/null
  [[ $(wc -l <"$jobs/jobs.txt") -eq 14 ]] || fail "$(wc -l <"$jobs/jobs.txt") jobs, not 7 x 2"
  timeout 120 "$root/deploy/study-jobs" parallel "$jobs" --sshlogin 2/: 2>"$tmp/run.err" ||
    fail "parallel: $(tail -n 3 "$tmp/run.err")"
elif [[ $mode == slurm ]]; then
  start_slurm
  "$root/deploy/study-jobs" write "$jobs" -- "${opts[@]}" --job-runs 2 2>/dev/null
  [[ $(wc -l <"$jobs/jobs.txt") -eq 7 ]] || fail "$(wc -l <"$jobs/jobs.txt") jobs, not 7"
  # 4 array tasks of 2 lines (the last of 1): the lines-per-task path too.
  IAC_SLURM_MAX_ARRAY=4 timeout 120 "$root/deploy/study-jobs" slurm "$jobs" >/dev/null 2>"$tmp/run.err" ||
    fail "sbatch: $(tail -n 3 "$tmp/run.err") $(cat "$jobs"/slurm-*.log 2>/dev/null | tail -n 5)"
  [[ $(ls "$jobs"/slurm-*.log | wc -l) -eq 4 ]] || fail "not 4 array tasks"
else
  fail "unknown mode '$mode' (parallel or slurm)"
fi
"$root/deploy/study-jobs" collect "$jobs" >/dev/null 2>"$tmp/collect.err" ||
  fail "collect: $(tail -n 3 "$tmp/collect.err")"
same_tables "$tmp/builtin" "$jobs"

if [[ $mode == parallel ]]; then
  # collect refuses a missing result, naming it, and a result of another
  # config, naming the field; --job past the list is a usage error.
  expect_error() {  # WANT-EXIT TEXT
    local rc=0
    "$root/deploy/study-jobs" collect "$jobs" >/dev/null 2>"$tmp/err" || rc=$?
    [[ $rc -eq $1 ]] || fail "collect exited $rc, not $1"
    grep -q -- "$2" "$tmp/err" || fail "collect's error lacks '$2': $(cat "$tmp/err")"
  }
  mv "$jobs/runs/job-3.json" "$tmp/job-3.json"
  expect_error 1 "1 of 14 job results are missing: .*runs/job-3.json"
  mv "$tmp/job-3.json" "$jobs/runs/job-3.json"
  sed -i 's/"epsilon":0.6,/"epsilon":0.5,/' "$jobs/runs/job-1.json"
  expect_error 1 "job-1.json: config/policy/epsilon: differs from the plan's"
  rc=0
  "$exe" study "${opts[@]}" -o "$jobs" --job 15 2>"$tmp/err" || rc=$?
  [[ $rc -eq 2 ]] && grep -q -- "--job: is 15; the study has 14 jobs" "$tmp/err" || fail "--job 15: exit $rc"
fi
echo "study jobs ($mode): ok"
