#!/usr/bin/env bash
# deploy/pki (docs/security.md): what it makes and what it refuses. init's six
# identities verify against the CA; a tampered permissions document, a
# certificate of another CA and one that ends within a day are each named by
# verify (exit 1); a request whose CN is not the identity's name, a second
# init and an unknown role are usage errors (exit 2) that leave nothing
# behind; a robot granted one domain joins that domain and no other (Cyclone's
# join access control, through iac-tool status).
#   pki_test.sh IAC_TOOL
# Exit 77 (skipped) without openssl or Cyclone's security plugins.
set -uo pipefail
TOOL=$1
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PKI=$ROOT/deploy/pki
XML=$ROOT/deploy/cyclonedds-loopback.xml
command -v openssl >/dev/null || { echo "SKIP: openssl is not installed"; exit 77; }
compgen -G "/usr/lib/*/libddsc0debian/libdds_security_auth.so" >/dev/null ||
  { echo "SKIP: no Cyclone DDS security plugins (libddsc0debian)"; exit 77; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
# expect CODE WHAT CMD...: CMD exits CODE; its stderr is kept in $work/err.
expect() {
  local code=$1 what=$2 rc
  shift 2
  "$@" >"$work/out" 2>"$work/err"
  rc=$?
  ((rc == code)) || fail "$what: exit $rc, not $code ($(head -c 300 "$work/err"))"
}
err_has() { grep -q -- "$2" "$work/err" || fail "$1: stderr lacks '$2' ($(head -c 300 "$work/err"))"; }

D=$work/pki
expect 0 "init" "$PKI" init --dir "$D"
expect 0 "verify of a fresh PKI" "$PKI" verify --dir "$D"
expect 0 "list" "$PKI" list --dir "$D"
[[ $(tail -n +2 "$work/out" | wc -l) == 6 ]] || fail "list shows $(tail -n +2 "$work/out" | wc -l) identities, not 6"
for id in world_bridge predictor assessor selector recorder monitor; do
  [[ -r "$D/identities/$id/security.xml" && -r "$D/identities/$id/permissions.p7s" ]] || fail "init made no identity $id"
  [[ $(stat -c %a "$D/identities/$id/key.pem") == 600 ]] || fail "$id's key is not mode 600"
done
grep -q '<topic>iac/motor_command</topic>' "$D/identities/selector/permissions.xml" || fail "the selector may not publish MotorCommand"
! grep -q 'motor_command' <(sed -n '/<publish>/,/<\/publish>/p' "$D/identities/world_bridge/permissions.xml") ||
  fail "the world bridge may publish MotorCommand"
! grep -q '<publish>' "$D/identities/monitor/permissions.xml" || fail "the monitor may publish"
expect 2 "a second init" "$PKI" init --dir "$D" && err_has "a second init" "a CA exists"
expect 2 "an unknown role" "$PKI" add-identity x --role no-such-role --dir "$D"
expect 2 "a request for another CN" "$PKI" add-robot r1 --csr "$D/identities/selector/request.csr" --dir "$D" &&
  err_has "a request for another CN" "not CN=r1"
[[ ! -e "$D/identities/r1" ]] || fail "a refused request left identities/r1 behind"

# A tampered grant, a certificate of another CA, one ending within a day: each named.
cp -r "$D" "$work/bad"
sed -i 's|<topic>iac/learning_progress</topic>|<topic>iac/motor_command</topic>|' "$work/bad/identities/assessor/permissions.p7s"
expect 1 "verify of a tampered grant" "$PKI" verify --dir "$work/bad" &&
  err_has "tampered" "assessor/permissions.p7s: not signed by the CA"
expect 0 "a second CA" "$PKI" init --dir "$work/other"
cp "$work/other/identities/selector/cert.pem" "$work/bad/identities/selector/cert.pem"
expect 1 "verify of another CA's certificate" "$PKI" verify --dir "$work/bad" &&
  err_has "another CA" "selector/cert.pem: not a certificate of the CA"
expect 0 "a one-day identity" "$PKI" add-identity shortlived --role monitor --days 1 --dir "$D"
expect 1 "verify of a certificate ending within a day" "$PKI" verify --dir "$D" &&
  err_has "one day" "shortlived/cert.pem: expires within a day"
rm -rf "$D/identities/shortlived"

# A robot granted one domain joins it and no other: two domains of this
# test's own in [40, 60), claimed with the lock files of
# tests/integration/stack.cc's TestDomain(), held until this script ends.
domains=()
for i in $(seq 0 19); do
  d=$((40 + ($$ + i) % 20))
  exec {lock}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
  if flock -n "$lock"; then domains+=("$d"); else exec {lock}>&-; fi
  ((${#domains[@]} == 2)) && break
done
((${#domains[@]} == 2)) || { echo "FAIL: no two free DDS domains in [40, 60)"; exit 1; }
mine=${domains[0]} other=${domains[1]}
expect 0 "add-robot --domain $mine" "$PKI" add-robot bot --domain "$mine" --dir "$D"
grep -q "<domains><id>$mine</id></domains>" "$D/identities/bot/permissions.xml" || fail "bot's grant is not for domain $mine"
expect 0 "bot on domain $mine" "$TOOL" status --domain "$mine" --dds-config "$XML,$D/identities/bot/security.xml" --listen 0.2
expect 1 "bot on domain $other" "$TOOL" status --domain "$other" --dds-config "$XML,$D/identities/bot/security.xml" --listen 0.2 &&
  err_has "bot on domain $other" "not allowed to create participant"

if ((failures)); then
  echo "$failures check(s) failed"
  exit 1
fi
echo "ok: deploy/pki makes, verifies and refuses as documented"
