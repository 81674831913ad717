#!/usr/bin/env bash
# The example supervisors, C and Python: decisions on synthetic contacts equal
# the documented policy (docs/supervisor.md).
. "$(dirname "$0")/../unit/tools/env.sh"
exec "$PY" tests/unit/tools/check_supervisor.py build/bin/contactd-supervisor-example \
  tools/examples/supervisor.py "$PY" "$URL"
