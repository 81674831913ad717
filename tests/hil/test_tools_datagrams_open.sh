#!/usr/bin/env bash
# The other host's crafted datagrams with the group opened deliberately: they
# arrive, are refused, nothing dies: see tests/hil/daemon_security.py (wire-open).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_security.py wire-open
