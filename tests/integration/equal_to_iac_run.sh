# Sourced by the stack tests: expect_equal_to_iac_run BUILD STACK_DIR WORK
# exports the recording of the stack in STACK_DIR with `iac-tool export
# --runner-layout` into WORK/export, runs iac-run with the stack's resolved
# config into WORK/ref, and calls the caller's `fail` unless trace.csv and
# splits.csv are equal byte for byte.
expect_equal_to_iac_run() {
  local build=$1 dir=$2 work=$3 rec f
  rec=$(ls "$dir"/*.mcap)
  "$build/services/iac-tool" export "$rec" --runner-layout "$work/export" >/dev/null 2>&1 || fail "export"
  "$build/services/runner/iac-run" --config "$dir/experiment.json" --out "$work/ref" -q \
    >/dev/null 2>&1 || fail "iac-run"
  for f in trace.csv splits.csv; do
    cmp -s "$work/export/$f" "$work/ref/$f" ||
      fail "$f differs from iac-run's: $(diff "$work/export/$f" "$work/ref/$f" | head -4)"
  done
}
