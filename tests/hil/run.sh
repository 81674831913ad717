#!/usr/bin/env bash
# The HIL harness: runs tests/hil/test_*.sh (or the ones named) on real
# SocketCAN vcan interfaces — the host's where it has vcan, the user-mode
# kernel's where it does not (scripts/can-env.sh) — and returns their status.
#   tests/hil/run.sh [test_name.sh ...]
cd "$(dirname "$0")/../.." || exit 1
exec scripts/can-env.sh tests/hil/run-tests.sh "$@"
