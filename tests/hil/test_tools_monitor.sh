#!/usr/bin/env bash
# contactd-monitor: --once/--json snapshots equal what was published (Python
# encoder, C decoder), the text view, live JSON lines, the no-daemon and
# bad-configuration errors.
. "$(dirname "$0")/../unit/tools/env.sh"
exec "$PY" tests/unit/tools/check_monitor.py build/bin/contactd-monitor "$URL"
