#!/usr/bin/env bash
# Runs inside a CAN-capable, private network environment (a network namespace
# on a host with vcan, or the user-mode kernel): creates the test bed's
# interfaces, enables multicast on loopback for LCM, runs the HIL tests.
# Usage: inside.sh REPO STATUSFILE [TEST...]
set -u
repo=$1 status_file=$2; shift 2
cd "$repo" || { echo 1 > "$status_file"; exit 1; }
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:$PATH
export CONTACTD_HIL=1
export LCM_DEFAULT_URL='udpm://239.255.76.67:7667?ttl=0'
export PYTHONPATH="$repo/build/gen/python${PYTHONPATH:+:$PYTHONPATH}"

ip link set lo up multicast on
ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
./vcan_setup.sh up vcan0 vcan1 vcan2 vcan3 || { echo 1 > "$status_file"; exit 1; }

if [ $# -gt 0 ]; then tests=("$@"); else
  mapfile -t tests < <(cd tests/hil && ls t_*.sh 2>/dev/null | sort)
fi
passed=0 failed=0 failures=()
if [ ${#tests[@]} -eq 0 ]; then echo "HIL: no tests found in tests/hil/"; failed=1; failures+=("(none)"); fi
for t in "${tests[@]}"; do
  t=$(basename "$t")
  [ -x "tests/hil/$t" ] || { echo "HIL: tests/hil/$t is missing or not executable"; failed=$((failed+1)); failures+=("$t"); continue; }
  echo "---- HIL $t"
  start=$(date +%s.%N)
  timeout --kill-after=10 "${CONTACTD_HIL_TEST_TIMEOUT:-300}" "tests/hil/$t"
  rc=$?
  secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')
  if [ $rc -eq 0 ]; then passed=$((passed+1)); echo "---- PASS $t (${secs}s)";
  else failed=$((failed+1)); failures+=("$t"); echo "---- FAIL $t (exit $rc, ${secs}s)"; fi
done
[ $failed -eq 0 ] || echo "HIL failures: ${failures[*]}"
echo "HIL: $passed passed, $failed failed"
[ $failed -eq 0 ] && echo 0 > "$status_file" || echo 1 > "$status_file"
