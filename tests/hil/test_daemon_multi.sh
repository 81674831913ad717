#!/usr/bin/env bash
# contactd live in the vcan bed: see tests/hil/daemon_hil.py (multi).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_hil.py multi
