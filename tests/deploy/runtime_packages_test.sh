#!/usr/bin/env bash
# deploy/runtime-packages on the built executables: the Debian packages of the
# libraries they load, which the image's runtime stage installs. Every
# library ldd lists must be held by a package of the list, no package may be
# a -dev one, and a script (not an executable) is a usage error.
#   runtime_packages_test.sh EXECUTABLE...
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
out=$("$ROOT/deploy/runtime-packages" "$@") || { echo "FAIL: deploy/runtime-packages $* exited $?"; exit 1; }
fail() { echo "FAIL: $*"; echo "$out"; exit 1; }
grep -q -- '-dev$' <<<"$out" && fail "a -dev package among the runtime packages"
# Every library ldd lists is a file of one of the listed packages (dpkg -L).
files=$(dpkg-query -L $out 2>/dev/null | sort -u)
for lib in $(ldd "$@" | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u); do
  r=$(realpath "$lib")
  grep -qxF -e "$lib" -e "$r" -e "${r#/usr}" -e "/usr$r" <<<"$files" || fail "$lib is in none of the listed packages"
done
grep -qx libddsc0debian <<<"$out" || fail "no libddsc0debian (Cyclone DDS) in the list"
"$ROOT/deploy/runtime-packages" "$ROOT/deploy/iac-stack" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "a script is not refused with exit 2"
echo "ok: $(wc -l <<<"$out") runtime packages, none -dev: $(paste -sd ' ' <<<"$out")"
