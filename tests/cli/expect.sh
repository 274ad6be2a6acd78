#!/usr/bin/env bash
# expect.sh STATUS PATTERN -- COMMAND...
# Runs COMMAND; passes when it exits with STATUS (or any non-zero status for "fail") and its
# output (stdout and stderr together) matches the extended regular expression PATTERN.
set -u
want=$1 pattern=$2
shift 3
out=$("$@" 2>&1)
status=$?
echo "$out"
if [[ "$want" == "fail" ]]; then
  [[ $status -ne 0 ]] || { echo "expected a non-zero exit status, got 0"; exit 1; }
else
  [[ $status -eq $want ]] || { echo "expected exit status $want, got $status"; exit 1; }
fi
grep -Eq -- "$pattern" <<<"$out" || { echo "output does not match: $pattern"; exit 1; }
