#!/usr/bin/env bash
# ctest driver for the @mcap/core cross-check (docs/mcap.md):
#   run_mcap_core_check.sh FIXTURE_BIN CHECK_SCRIPT NPM_DIR WORK_DIR
# Installs @mcap/core and fzstd from the npm registry into NPM_DIR once (if
# missing), writes sample files with our writer, and reads them with
# @mcap/core. Exits 77 (ctest SKIP) only when node or npm is not installed.
set -euo pipefail
fixture=$1 script=$2 npm_dir=$3 work=$4

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "SKIP: node or npm is not installed"
  exit 77
fi

mkdir -p "$npm_dir"
installed() {
  [[ -f "$npm_dir/node_modules/@mcap/core/package.json" && -f "$npm_dir/node_modules/fzstd/package.json" ]]
}
if ! installed; then
  (
    # One installer at a time per build tree.
    flock 9
    if ! installed; then
      echo "installing @mcap/core and fzstd into $npm_dir"
      [[ -f "$npm_dir/package.json" ]] || echo '{"name":"iac-mcap-check","private":true}' >"$npm_dir/package.json"
      npm install --prefix "$npm_dir" --no-audit --no-fund --loglevel=error '@mcap/core@^2' 'fzstd@^0.1'
    fi
  ) 9>"$npm_dir/.install.lock"
fi
echo "@mcap/core $(node -p "require('$npm_dir/node_modules/@mcap/core/package.json').version")," \
  "fzstd $(node -p "require('$npm_dir/node_modules/fzstd/package.json').version"), node $(node --version)"

rm -rf "$work"
mkdir -p "$work"
"$fixture" "$work"
node "$script" "$npm_dir" "$work"/*.json
