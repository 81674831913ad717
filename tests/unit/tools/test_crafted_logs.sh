#!/usr/bin/env bash
# The log-reading tools against crafted LCM logs (tests/unit/tools/check_crafted_logs.py):
# one line of why or the bad record skipped, never a traceback or a hang.
#   test_crafted_logs.sh [plots] [export]     (default: both)
cd "$(dirname "$0")/../../.." || exit 1
PY=build/tools/python3
[ -x "$PY" ] || { echo "$PY is not built (run make)"; echo "crafted_logs: 0 passed, 1 failed"; exit 1; }
tools=("$@"); [ ${#tools[@]} -gt 0 ] || tools=(plots export)
passed=0 failed=0
for t in "${tools[@]}"; do
  case $t in
    plots) cmd=("$PY" tools/plots/contactd_plots.py {log} --out {out}) ;;
    export) cmd=(build/bin/contactd-export {log} --mcap {out}.mcap) ;;
    *) echo "test_crafted_logs.sh: unknown tool '$t' (plots, export)"; exit 2 ;;
  esac
  if "$PY" tests/unit/tools/check_crafted_logs.py "$t" -- "${cmd[@]}"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
  fi
done
echo "crafted_logs: $passed passed, $failed failed"
[ $failed -eq 0 ]
