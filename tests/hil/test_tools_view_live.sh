#!/usr/bin/env bash
# contactd-view live against the demo's live part (tools/demo/live.sh: the
# daemon on the vcan buses, contactd-replay, contactd-logger) inside the CAN bed:
# what the view streams to its page is what contactd-logger recorded.
. "$(dirname "$0")/../unit/tools/env.sh"
[ -n "${CONTACTD_CANENV:-}" ] || { echo "test_tools_view_live.sh needs the CAN environment: tests/hil/run.sh test_tools_view_live.sh"; exit 1; }
for f in build/bin/contactd build/bin/contactd-sim build/bin/contactd-replay build/bin/contactd-view; do
  [ -x "$f" ] || { echo "$f is not built"; exit 1; }
done
exec "$PY" tests/unit/tools/check_view_live.py "$URL"
