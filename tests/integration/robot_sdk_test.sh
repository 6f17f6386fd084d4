#!/usr/bin/env bash
# Tests the robot SDK end to end (docs/robots.md):
#  1. `cmake --install BUILD --component robot` into a prefix of its own puts
#     the library, the headers, the CMake package and iac_robot.pc there, and
#     nothing else;
#  2. a copy of examples/robot, outside the repository, builds against that
#     prefix with find_package(iac_robot) (only the prefix's headers on its
#     include path), and once more with pkg-config alone;
#  3. `deploy/iac-stack run --robot external` waits, saying so, for a robot;
#     the CMake-built robot, started with the flags the launcher printed,
#     makes the run's STEPS steps and the run ends cleanly (summary ok, every
#     step recorded, the recording healthy). Meanwhile deploy/iac-healthcheck
#     (the image's HEALTHCHECK) finds the recorder healthy (also as the child
#     of docker-init) and the predictor, which waits for the robot's
#     WorldSpec, not, nor a shell;
#  4. `run --robot PATH` with the pkg-config-built robot makes the same run:
#     every transition equal to the first run's, and each one the template's
#     world (s(t+1) = 3m, 0.8 sin(6 pi m), or noise in [-1, 1]);
#  5. the launcher's refusals: a robot path that is not a program, a
#     --dds-config without --robot external or with the template unfilled
#     (exit 2), and an external robot that never comes (exit 1, named).
#   robot_sdk_test.sh BUILD_DIR CXX_COMPILER [SANITIZE]
set -uo pipefail
BUILD=$(cd "$1" && pwd) CXX=$2 SANITIZE=${3:-}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
STEPS=${STEPS:-1000}
SEED=5
TOOL=$BUILD/services/iac-tool
# A fixed folder in the build tree (ccache finds the same paths again),
# removed once the test passed.
work=$BUILD/robot-sdk-test
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix

# Two domains of their own in [100, 230), claimed with the lock files of
# tests/integration/stack.cc's TestDomain(), held until this script ends.
domains=()
for i in $(seq 0 129); do
  d=$((100 + ($$ + i) % 130))
  exec {lock}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
  if flock -n "$lock"; then domains+=("$d"); else exec {lock}>&-; fi
  ((${#domains[@]} == 2)) && break
done
((${#domains[@]} == 2)) || { echo "FAIL: no two free DDS domains in [100, 230)"; exit 1; }

stack() { IAC_BUILD_DIR=$BUILD "$ROOT/deploy/iac-stack" "$@"; }
robot_pid=""
cleanup() {
  [[ -n "$robot_pid" ]] && kill -TERM "$robot_pid" 2>/dev/null
  for d in ext path never; do stack down --out "$work/$d" --grace 2 >/dev/null 2>&1; done
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$work"/*.log; do echo "--- $f"; tail -n 15 "$f"; done
  exit 1
}
run() {  # run LOG COMMAND...: the command's output into LOG; fails naming it
  local log=$1
  shift
  "$@" >"$work/$log.log" 2>&1 || fail "$* (exit $?)"
}

# 1. The install.
run install cmake --install "$BUILD" --prefix "$prefix" --component robot
for f in lib/libiac_robot.a include/iac_robot/iac/robot.h include/iac_robot/services/robot/robot_client.h \
  lib/cmake/iac_robot/iac_robotConfig.cmake lib/cmake/iac_robot/iac_robotConfigVersion.cmake \
  lib/cmake/iac_robot/iac_robotTargets.cmake lib/pkgconfig/iac_robot.pc \
  share/iac_robot/cyclonedds-remote.xml.in share/iac_robot/examples/robot/main.cc; do
  [[ -f "$prefix/$f" ]] || fail "the install has no $f"
done
others=$(cd "$prefix" && find . -type f | grep -vE '^\./(lib/libiac_robot\.a|lib/cmake/iac_robot/|lib/pkgconfig/iac_robot\.pc|include/iac_robot/|share/iac_robot/)')
[[ -z "$others" ]] || fail "the robot component installs more than the SDK: $others"

echo "install: ${SECONDS}s"
# 2. The template robot, out of tree: with CMake, then with pkg-config.
cp -r "$ROOT/examples/robot" "$work/src"
flags=()
[[ -n "$SANITIZE" ]] && flags=("-DCMAKE_CXX_FLAGS=-fsanitize=$SANITIZE" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=$SANITIZE")
launcher=() compiler=("$CXX")
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache) compiler=(ccache "$CXX")
fi
run configure cmake -S "$work/src" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_CXX_COMPILER="$CXX" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON "${launcher[@]}" "${flags[@]}"
run build cmake --build "$work/build"
/usr/bin/python3 - "$work/build/compile_commands.json" "$prefix" <<'PY' || fail "the template saw headers outside the SDK"
import json, shlex, sys
cmds, prefix = json.load(open(sys.argv[1])), sys.argv[2]
for c in cmds:
    words = shlex.split(c["command"])
    dirs = [w[2:] or words[i + 1] for i, w in enumerate(words) if w.startswith("-I")]
    dirs += [words[i + 1] for i, w in enumerate(words) if w == "-isystem"]
    bad = [d for d in dirs if not d.startswith(prefix + "/")]
    if bad or not dirs:
        sys.exit(f"{c['file']}: include directories {dirs}: {bad} not in the SDK's prefix {prefix}")
PY
pc=$(PKG_CONFIG_PATH=$prefix/lib/pkgconfig pkg-config --cflags --libs iac_robot) ||
  fail "pkg-config does not find iac_robot in $prefix/lib/pkgconfig"
# shellcheck disable=SC2086  # pkg-config's words
run pkgconfig "${compiler[@]}" -std=c++20 ${SANITIZE:+-fsanitize=$SANITIZE} "$work/src/main.cc" $pc -o "$work/my-robot-pc"
for r in "$work/build/my-robot" "$work/my-robot-pc"; do
  "$r" --help 2>&1 | grep -q 'one-dimensional toy robot' || fail "$r --help"
done

echo "template built twice: ${SECONDS}s"
# 3. --robot external: the launcher waits for the robot, which gets the flags it printed.
common=(--set steps="$STEPS" --set seed="$SEED" --timeout 40)
stack run --no-dashboard --no-bridge --robot external --robot-timeout 40 --domain "${domains[0]}" --run-id sdk-ext \
  --out "$work/ext" "${common[@]}" >"$work/ext.log" 2>&1 &
stack_pid=$!
for _ in $(seq 1 300); do
  grep -q "start it with these flags" "$work/ext.log" && break
  kill -0 "$stack_pid" 2>/dev/null || break
  sleep 0.1
done
grep -q "waiting for a robot to appear on domain ${domains[0]} (run sdk-ext" "$work/ext.log" ||
  fail "iac-stack --robot external does not say it waits for the robot"
read -r -a robot_flags <<<"$(sed -n 's/.*start it with these flags: ROBOT-PROGRAM //p' "$work/ext.log")"
((${#robot_flags[@]})) || fail "iac-stack --robot external printed no flags for the robot"
# The image's HEALTHCHECK, on the services waiting for the robot.
health() { IAC_TOOL=$TOOL IAC_HEALTH_PID=$(cat "$work/ext/pids/$1.pid") "$ROOT/deploy/iac-healthcheck" --timeout "$2"; }
health recorder 5 >"$work/health.log" 2>&1 || fail "iac-healthcheck: the recorder is not healthy"
health predictor 1 >>"$work/health.log" 2>&1 && fail "iac-healthcheck: the predictor is healthy before the robot came"
grep -q 'predictor (domain '"${domains[0]}"', run sdk-ext) reports no healthy state' "$work/health.log" ||
  fail "iac-healthcheck does not name the unhealthy predictor"
# Under compose's init: true, PID 1 is "docker-init -- iac-recorder ARGS...".
mapfile -d '' -t rec_argv <"/proc/$(cat "$work/ext/pids/recorder.pid")/cmdline"
(exec -a docker-init /usr/bin/python3 -c 'import time; time.sleep(30)' -- "${rec_argv[@]}") &
init_pid=$!
for _ in $(seq 1 50); do  # until the subshell has exec'd
  [[ "$(tr '\0' ' ' <"/proc/$init_pid/cmdline" 2>/dev/null)" == docker-init* ]] && break
  sleep 0.05
done
IAC_TOOL=$TOOL IAC_HEALTH_PID=$init_pid "$ROOT/deploy/iac-healthcheck" >>"$work/health.log" 2>&1 ||
  fail "iac-healthcheck: the recorder under docker-init is not healthy"
kill "$init_pid"
IAC_TOOL=$TOOL IAC_HEALTH_PID=$$ "$ROOT/deploy/iac-healthcheck" >>"$work/health.log" 2>&1 &&
  fail "iac-healthcheck: a shell is healthy"
grep -q "runs 'bash', not an iac service" "$work/health.log" || fail "iac-healthcheck does not name what runs"
"$work/build/my-robot" "${robot_flags[@]}" >"$work/robot.log" 2>&1 &
robot_pid=$!
for _ in $(seq 1 600); do
  kill -0 "$stack_pid" 2>/dev/null || break
  sleep 0.1
done
kill -0 "$stack_pid" 2>/dev/null && fail "iac-stack run --robot external did not end in 60 s"
wait "$stack_pid" || fail "iac-stack run --robot external exited with $?"
wait "$robot_pid" || fail "the robot exited with $?"
robot_pid=""
grep -q "a robot appeared on domain ${domains[0]}" "$work/ext.log" || fail "iac-stack did not say the robot appeared"

echo "run --robot external: ${SECONDS}s"
# 4. --robot PATH: the launcher starts the pkg-config-built robot itself.
run path stack run --no-dashboard --no-bridge --robot "$work/my-robot-pc" --domain "${domains[1]}" --run-id sdk-path \
  --out "$work/path" "${common[@]}"
grep -q "^# $work/my-robot-pc " "$work/path/logs/world_bridge.log" || fail "--robot PATH did not run $work/my-robot-pc"
for d in ext path; do
  run "export-$d" "$TOOL" export "$work/$d/sdk-$d.mcap" --out "$work/$d/csv" --topic iac/transition
done
/usr/bin/python3 - "$work" "$STEPS" <<'PY' || fail "the runs differ or are not the template's world"
import csv, json, math, struct, sys
work, steps = sys.argv[1], int(sys.argv[2])
f32 = lambda x: struct.unpack("f", struct.pack("f", x))[0]
runs = {}
for d in ("ext", "path"):
    s = json.load(open(f"{work}/{d}/summary.json"))
    rec = s["recorded"]
    assert s["status"] == "ok", (d, s["status"])
    assert rec["transitions"] == steps and rec["missing_steps"] == 0, (d, rec)
    assert s["recording_check"]["verdict"] == "healthy", (d, s["recording_check"])
    rows = list(csv.DictReader(open(f"{work}/{d}/csv/iac_transition.csv")))
    runs[d] = [(int(r["step"]), r["sm.0"], r["sm.1"], r["s_next.0"]) for r in rows]
assert runs["ext"] == runs["path"], "the two runs' transitions differ"
zones = [0, 0, 0]
for step, m, s, s_next in runs["ext"]:
    m, s_next = float(m), float(s_next)
    zone = 0 if m < f32(-1 / 3) else (1 if m < f32(1 / 3) else 2)
    zones[zone] += 1
    if zone == 0:
        assert -1 <= s_next <= 1, (step, m, s_next)
    else:
        want = f32(3.0 * m) if zone == 1 else f32(0.8 * math.sin(6.0 * math.pi * m))
        assert s_next == want, (step, m, s_next, want)
assert sorted(r[0] for r in runs["ext"]) == list(range(steps))
print(f"robot SDK: {steps} steps twice, equal; zones (noise, linear, sine) chosen {zones}")
PY

echo "run --robot PATH and the comparison: ${SECONDS}s"
# 5. What the launcher refuses.
refuse() {  # refuse CODE MESSAGE ARGS...
  local code=$1 msg=$2 rc
  shift 2
  stack "$@" >"$work/refuse.log" 2>&1
  rc=$?
  [[ $rc -eq $code ]] || fail "iac-stack $* exited $rc, not $code"
  grep -q -- "$msg" "$work/refuse.log" || fail "iac-stack $*: no '$msg' in: $(cat "$work/refuse.log")"
}
refuse 2 "is not an executable file" up --robot "$work/no-such-robot" --dry-run
refuse 2 "give it with --robot external" up --dds-config "$ROOT/deploy/cyclonedds-loopback.xml" --dry-run
refuse 2 "still holds @INTERFACE@ @PEERS@" up --robot external --dds-config "$ROOT/deploy/cyclonedds-remote.xml.in" --dry-run
stack up --robot external --dry-run --domain "${domains[1]}" >"$work/dry.log" 2>&1 || fail "up --robot external --dry-run"
grep -q '^# the robot (--robot external): ROBOT-PROGRAM ' "$work/dry.log" && ! grep -q iac-world-bridge "$work/dry.log" ||
  fail "up --robot external --dry-run: $(cat "$work/dry.log")"
refuse 1 "no robot appeared on domain ${domains[1]} (run sdk-never) in 1s" \
  up --robot external --robot-timeout 1 --domain "${domains[1]}" --run-id sdk-never --out "$work/never"
echo "refusals: ${SECONDS}s"
rm -rf "$work"  # about 250 MB (the library's debug info); kept after a failure
echo "ok: the robot SDK installs, builds out of tree (CMake and pkg-config), and runs external and as --robot PATH"
