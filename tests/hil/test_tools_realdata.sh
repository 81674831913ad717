#!/usr/bin/env bash
# The monitor and both example supervisors on real daemon output (a simulated
# tool contact, contactd --replay, lcm-logplayer).
. "$(dirname "$0")/../unit/tools/env.sh"
for f in build/bin/contactd build/bin/contactd-sim; do
  [ -x "$f" ] || { echo "$f is not built"; exit 1; }
done
exec "$PY" tests/unit/tools/check_realdata.py "$PY" "$URL"
