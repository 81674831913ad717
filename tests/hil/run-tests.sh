#!/usr/bin/env bash
# Runs HIL tests inside the CAN environment (scripts/can-env.sh sets it up:
# vcan0..vcan3, loopback multicast, LCM_DEFAULT_URL with ttl=0, cwd = repo).
# Usage: run-tests.sh [TEST...]   (default: every executable tests/hil/test_*.sh)
# Each test passes by exiting 0 within CONTACTD_HIL_TEST_TIMEOUT seconds.
set -u
export CONTACTD_HIL=1
if [ $# -gt 0 ]; then tests=("$@"); else
  mapfile -t tests < <(cd tests/hil && ls test_*.sh 2>/dev/null | sort)
fi
passed=0 failed=0 failures=()
# One naming convention for tests: a HIL test named otherwise would be skipped
# without a word, so it fails here.
for t in tests/hil/t_*.sh; do
  [ -e "$t" ] || continue
  echo "HIL: $t: HIL tests are named tests/hil/test_<name>.sh (CONTRIBUTING.md)"; failed=$((failed+1)); failures+=("$t")
done
if [ ${#tests[@]} -eq 0 ]; then echo "HIL: no tests found in tests/hil/"; failed=1; failures+=("(none)"); fi
for t in "${tests[@]}"; do
  t=$(basename "$t")
  if [ ! -x "tests/hil/$t" ]; then
    echo "HIL: tests/hil/$t is missing or not executable"; failed=$((failed+1)); failures+=("$t"); continue
  fi
  echo "---- HIL $t"
  start=$(date +%s.%N)
  timeout --kill-after=10 "${CONTACTD_HIL_TEST_TIMEOUT:-300}" "tests/hil/$t"
  rc=$?
  secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')
  if [ $rc -eq 0 ]; then passed=$((passed+1)); echo "---- PASS $t (${secs}s)"
  else failed=$((failed+1)); failures+=("$t"); echo "---- FAIL $t (exit $rc, ${secs}s)"; fi
done
[ $failed -eq 0 ] || echo "HIL failures: ${failures[*]}"
echo "HIL: $passed passed, $failed failed"
[ $failed -eq 0 ]
