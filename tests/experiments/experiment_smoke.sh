#!/usr/bin/env bash
# The experiment commands end to end at CI size: iac-experiment toy-room,
# playground, study (one setting) and door (one setting), analyse, and the figures when
# /usr/bin/python3 has matplotlib (skipped otherwise); the exit codes of
# iac-experiment and iac-run. About 10 s.
#   experiment_smoke.sh IAC-EXPERIMENT FIGURES.PY IAC-RUN
set -euo pipefail
exe=$1 figures=$2 run=$3
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$exe" toy-room --quick --runs 2 --steps 1500 -j 2 -o "$out/toy" >/dev/null
"$exe" playground --quick --runs 2 --steps 2000 -j 2 -o "$out/play" >/dev/null
"$exe" study --quick --only "eps=0.6" -j 2 -o "$out/study" >/dev/null
"$exe" door --quick --only paper -j 2 -o "$out/door" >/dev/null
for f in toy/results.md toy/results.json toy/runs.csv toy/generalisation.csv toy/zone_shares.csv \
         toy/typical_IAC/trace.csv toy/typical_IAC/splits.csv toy/typical_IAC/generalisation.csv \
         play/results.md play/runs.csv play/typical/trace.csv play/typical/peaks.csv \
         study/study.md study/study.json door/door.md door/runs.csv door/curves.csv; do
  [[ -s "$out/$f" ]] || { echo "missing $f"; exit 1; }
done
grep -q "eps=0.6" "$out/study/study.md" || { echo "study.md lacks the setting"; exit 1; }
# 3 policies x 2 runs of the one setting, and a row per policy in door.md.
[[ $(wc -l < "$out/door/runs.csv") -eq 7 ]] || { echo "door runs.csv rows"; exit 1; }
for p in IAC Q_LEARNING RANDOM; do
  grep -q "| paper | $p |" "$out/door/door.md" || { echo "door.md lacks $p"; exit 1; }
done
# iac-run --help lists every policy on its --policy line and every world on
# its --world line: the names the config's errors list as the accepted ones.
policies=$({ "$run" --policy NOPE --print-config 2>&1 || true; } |
  sed -n 's/.*expected one of \([^)]*\)).*/\1/p')
worlds=$({ "$run" --world NOPE --print-config 2>&1 || true; } | sed -n 's/.*(expected \([^)]*\)).*/\1/p')
[[ -n "$policies" && -n "$worlds" ]] || { echo "no list of policies or worlds in the errors"; exit 1; }
help=$("$run" --help)
for p in ${policies//,/ }; do
  grep -- "--policy" <<<"$help" | grep -qw -- "$p" || { echo "iac-run --help: --policy lacks $p"; exit 1; }
done
for w in ${worlds//,/ }; do
  [[ $w == or ]] && continue
  grep -- "--world" <<<"$help" | grep -qw -- "$w" || { echo "iac-run --help: --world lacks $w"; exit 1; }
done
# 2 runs x 4 policies x 16 evaluations (0, 100, ..., 1500) + header.
[[ $(wc -l < "$out/toy/generalisation.csv") -eq $((2 * 4 * 16 + 1)) ]] || { echo "generalisation.csv rows"; exit 1; }
"$exe" analyse "$out/play/typical" >/dev/null
[[ -s "$out/play/typical/table1.json" ]]
"$exe" analyse "$out/toy/typical_IAC" >/dev/null
[[ -s "$out/toy/typical_IAC/shift.json" ]]
# Bad input gets an error naming the field, and exit code 2.
rc=0
"$exe" toy-room --quick -o "$out/bad" --set policy.temperature=0 2>"$out/err" || rc=$?
[[ $rc -eq 2 ]] || { echo "a bad field exited $rc, not 2"; exit 1; }
grep -q "policy.temperature" "$out/err"
# The exit codes: 0 for --help, 2 for a usage or configuration error, 1 for
# a runtime failure.
expect_exit() {
  local want=$1 rc=0
  shift
  "$@" >/dev/null 2>&1 || rc=$?
  [[ $rc -eq $want ]] || { echo "exit $rc, not $want: $*"; exit 1; }
}
: >"$out/a-file"
expect_exit 0 "$exe" --help
expect_exit 0 "$exe" toy-room --help
expect_exit 2 "$exe" toy-room -o "$out/x" -c "$out/no-such-config.json"
expect_exit 2 "$exe" toy-room -o "$out/x" --no-such-flag
expect_exit 2 "$exe" playground -o "$out/x" --runs 1 --steps 100 --set no_such_field=1
expect_exit 1 "$exe" analyse "$out/study"  # a folder without trace.csv
expect_exit 1 "$exe" playground -o "$out/a-file/sub" --runs 1 --steps 100
expect_exit 0 "$run" --help
expect_exit 0 "$run" --steps 100 -q -o "$out/run"
[[ -s "$out/run/trace.csv" ]] || { echo "iac-run wrote no trace"; exit 1; }
expect_exit 2 "$run" -c "$out/no-such-config.json"
expect_exit 2 "$run" --no-such-flag
expect_exit 2 "$run" --steps 100 -q -o "$out/run" --set policy.epsilon=1.5
expect_exit 1 "$run" --steps 100 -q -o "$out/a-file/sub"
if /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null; then
  /usr/bin/python3 "$figures" all "$out/toy" --out "$out/fig" >/dev/null
  /usr/bin/python3 "$figures" all "$out/play" --out "$out/fig" >/dev/null
  /usr/bin/python3 "$figures" all "$out/door" --out "$out/fig" >/dev/null
  for f in fig4_zone_shares fig5_region_errors fig6_generalisation fig8_playground door; do
    [[ -s "$out/fig/$f.png" && -s "$out/fig/$f.svg" ]] || { echo "missing figure $f"; exit 1; }
  done
fi
echo "experiment smoke test: ok"
