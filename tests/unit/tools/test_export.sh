#!/usr/bin/env bash
# contactd-export read back with the mcap reader (tests/unit/tools/check_export.py).
set -u
cd "$(dirname "$0")/../../.." || exit 1
PY=build/tools/python3
for f in "$PY" build/bin/contactd build/bin/contactd-sim build/bin/contactd-export; do
  [ -x "$f" ] || { echo "t_export: $f is not built (run make)"; echo "export: 0 passed, 1 failed"; exit 1; }
done
exec "$PY" tests/unit/tools/check_export.py "$PY"
