#!/usr/bin/env bash
# The demo's contacts-against-truth summary on a scenario with known answers.
. "$(dirname "$0")/../unit/tools/env.sh"
exec "$PY" tests/unit/tools/check_summary.py "$PY" tools/demo/summary.py
