#!/usr/bin/env bash
# contactd-canopen without CAN: the shipped DBCs and YAML fragments are what
# the tool makes from their mappings now, cantools reads the TPDOs as the
# CiA 402 units say they should be, the daemon takes the fragments, and bad
# mappings are refused naming the file and the node (check_canopen.py).
set -u
cd "$(dirname "$0")/../../.." || exit 1
PY=build/tools/python3
for f in "$PY" build/bin/contactd; do
  [ -x "$f" ] || { echo "test_canopen: $f is not built (run make)"; echo "canopen: 0 passed, 1 failed"; exit 1; }
done
exec "$PY" tests/unit/tools/check_canopen.py
