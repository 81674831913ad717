#!/usr/bin/env bash
# contactd --check on the configurations built from the device profiles:
# valid, every frame each will send listed, bus loads, and a unit the
# drivers do not convert refused with the DBC's file and line
# (tests/unit/daemon/check_profiles.py).
set -u
cd "$(dirname "$0")/../../.." || exit 1
for f in build/bin/contactd; do
  [ -x "$f" ] || { echo "test_profiles: $f is not built (run make)"; echo "profiles: 0 passed, 1 failed"; exit 1; }
done
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/unit/daemon/check_profiles.py
