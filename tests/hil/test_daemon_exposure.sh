#!/usr/bin/env bash
# The daemon's defences on a live daemon: see tests/hil/daemon_security.py (exposure).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_security.py exposure
