#!/usr/bin/env bash
# contactd live with device simulators (tests/hil/devsim.py): see tests/hil/daemon_devices.py (odrive).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_devices.py odrive
