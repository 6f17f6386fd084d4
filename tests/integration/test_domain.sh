# Sourced by the stack tests: claim_domain LO COUNT sets `domain` to a DDS
# domain in [LO, LO + COUNT) that no other test holds, claimed with a lock on
# /tmp/iac-test-domain-N (as tests/integration/stack.cc's TestDomain() does),
# held until the sourcing script ends; it exits 1 naming the range when every
# one is taken.
claim_domain() {
  local lo=$1 count=$2 i d
  domain=""
  for ((i = 0; i < count; i++)); do
    d=$((lo + ($$ + i) % count))
    exec {IAC_DOMAIN_LOCK}>"${TMPDIR:-/tmp}/iac-test-domain-$d"
    if flock -n "$IAC_DOMAIN_LOCK"; then domain=$d; return 0; fi
    exec {IAC_DOMAIN_LOCK}>&-
  done
  echo "FAIL: no free DDS domain in [$lo, $((lo + count)))"
  exit 1
}
