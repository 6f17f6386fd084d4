#!/usr/bin/env bash
# One entry point for setting up, building and running the project on Debian 12.
#   deploy/bootstrap.sh main    install what is missing, build, run the main job:
#                               the distributed stack on loopback (deploy/iac-stack run)
#   deploy/bootstrap.sh runner  the same toy room in one process, 10 seeds (iac-run)
#   deploy/bootstrap.sh test    install what is missing, build, run every test
#                               (plus once more under AddressSanitizer and UBSan)
#   deploy/bootstrap.sh bench   install, build (Release) and run the benchmarks
#   deploy/bootstrap.sh release install and build the Release tree (build-release)
#                               that deploy/bench-all runs: iac_bench and the programs
#   deploy/bootstrap.sh format  format the tree with clang-format-14 (test checks it)
#   deploy/bootstrap.sh build   install and build only
#   deploy/bootstrap.sh experiment toy-room|playground|study [--quick]
#                               the paper's experiments and the study (docs/experiments.md)
# Everything is incremental: a second call with nothing changed is quick.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
JOBS=${JOBS:-$(nproc)}

log() { printf '\033[1m[bootstrap]\033[0m %s\n' "$*" >&2; }

install_deps() {
  local missing=()
  while read -r pkg; do
    [[ -z "$pkg" || "$pkg" == \#* ]] && continue
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done < deploy/debian-packages.txt
  if ((${#missing[@]})); then
    log "installing ${missing[*]}"
    local sudo=""
    [[ $(id -u) -ne 0 ]] && sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# ccache, when installed (deploy/debian-packages.txt lists it), keeps compiled
# objects between builds and between clones of the tree: paths under the tree
# are hashed relative to it (a define that holds a path still misses).
ccache_args() {
  CCACHE=()
  command -v ccache >/dev/null || return 0
  export CCACHE_BASEDIR=$ROOT CCACHE_NOHASHDIR=1
  CCACHE=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
}

# build DIR [--target T]... [cmake args...]
build() {
  local dir=$1
  shift
  local target=()
  while [[ "${1:-}" == --target ]]; do
    target+=(--target "$2")
    shift 2
  done
  ccache_args  # after install_deps, which installs it
  if [[ ! -f "$dir/build.ninja" ]]; then
    cmake -S . -B "$dir" -G Ninja "${CCACHE[@]}" "$@"
  fi
  cmake --build "$dir" -j "$JOBS" "${target[@]}"
}

cmd=${1:-main}
shift || true
case "$cmd" in
  build)
    install_deps
    build build
    ;;
  main)
    install_deps
    build build
    out=${OUT:-out/main}
    log "the stack on loopback: toy room, IAC, lockstep, deploy/experiment.json -> $out"
    deploy/iac-stack run --out "$out" "$@"
    ;;
  runner)
    install_deps
    build build
    out=${OUT:-out/runner}
    log "in one process: toy room, IAC, 5000 steps, 10 seeds -> $out"
    ./build/services/runner/iac-run --world toy_room --policy IAC --steps 5000 --runs 10 \
      --seed 1 --out "$out" "$@"
    ./build/services/runner/iac-run --print-config --world toy_room >/dev/null
    python3 - "$out/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("seed  first split (step, dim, cut)      zone shares f1/f2/f3 after step 1000")
for r in s["runs"]:
    fs = r["first_split"]
    w = r["label_shares"]["zone"]["shares"][2:]
    tot = [sum(x[i] for x in w) / len(w) for i in range(3)]
    print(f'{r["seed"]:>4}  {fs["step"]:>5} {fs["dim_name"]:>10} {fs["cut"]:.4f}   '
          + " / ".join(f"{v:.2f}" for v in tot))
PY
    ;;
  test)
    install_deps
    log "formatting (clang-format-14; to fix a tree: deploy/bootstrap.sh format)"
    git ls-files '*.cc' '*.h' '*.proto' | xargs clang-format-14 --dry-run --Werror
    build build
    ctest --test-dir build --output-on-failure -j "$JOBS"
    log "again under AddressSanitizer and UBSan"
    # -O1, as ASan's own documentation advises: a usable speed for the stack
    # tests, with assertions on and frames kept (-fno-omit-frame-pointer).
    build build-asan -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-g -O1" \
      "-DCMAKE_C_FLAGS_DEBUG=-g -O1" -DIAC_SANITIZE=address,undefined -DIAC_BENCHMARKS=OFF
    ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir build-asan --output-on-failure -j "$JOBS"
    ;;
  experiment)
    install_deps
    build build
    deploy/experiment "$@"
    ;;
  format)
    install_deps
    git ls-files '*.cc' '*.h' '*.proto' | xargs clang-format-14 -i
    ;;
  release)
    install_deps
    t=()
    for x in iac_bench iac-run iac-tool iac-recorder iac-world-bridge iac-predictor iac-assessor iac-selector; do
      t+=(--target "$x")
    done
    build build-release "${t[@]}" -DCMAKE_BUILD_TYPE=Release
    ;;
  bench)
    install_deps
    build build-release --target iac_bench -DCMAKE_BUILD_TYPE=Release
    ./build-release/tests/bench/iac_bench --benchmark_counters_tabular=true "$@"
    ;;
  -h|--help)
    sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
    ;;
  *)
    echo "bootstrap.sh: error: unknown command '$cmd' (main, runner, test, bench, release, build, experiment or format; see --help)" >&2
    exit 2
    ;;
esac
