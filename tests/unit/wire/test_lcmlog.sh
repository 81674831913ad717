#!/usr/bin/env bash
# wire/lcmlog.py, the one LCM log reader of the Python programs, against the
# lcm package's reader and on damaged logs (tests/unit/wire/check_lcmlog.py).
set -u
cd "$(dirname "$0")/../../.." || exit 1
PY=build/tools/python3
for f in "$PY" build/lib/libcontactd_lcmlog.so build/gen/python; do
  [ -e "$f" ] || { echo "lcmlog: $f is not built (run make)"; echo "lcmlog: 0 passed, 1 failed"; exit 1; }
done
exec "$PY" tests/unit/wire/check_lcmlog.py
