#!/usr/bin/env bash
# Runs each Check unit-test runner and exits non-zero if any failed.
# CK_FORK stays on (the default) so a crash in one test is reported, not fatal.
set -u
status=0
for r in "$@"; do
  echo "== $r"
  "$r" || status=1
done
exit $status
