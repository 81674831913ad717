#!/usr/bin/env bash
# Supervisors believe only contactd: spoofed heartbeats, replays, a forged
# ack against a real refusal: see tests/hil/daemon_security.py (spoof).
set -u
cd "$(dirname "$0")/../.." || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
exec "$PY" tests/hil/daemon_security.py spoof
