#!/usr/bin/env bash
# Datagrams that crash liblcm subscribers, against every contactd program
# that listens, from this host and another: see tests/hil/daemon_security.py (wire).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_security.py wire
