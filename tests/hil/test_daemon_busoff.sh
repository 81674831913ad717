#!/usr/bin/env bash
# A forged bus-off report while the bus's data flows is not believed; the same
# on a silent bus is: see tests/hil/daemon_security.py (busoff).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_security.py busoff
