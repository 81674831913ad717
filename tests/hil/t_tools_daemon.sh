#!/usr/bin/env bash
# contactd-monitor against the real daemon running live on the vcan buses (no
# traffic): its snapshot describes the daemon's configuration, and the final
# STOPPED status reaches it on SIGTERM. Needs SocketCAN: only in the CAN bed.
. "$(dirname "$0")/../unit/tools/env.sh"
[ -n "${CONTACTD_CANENV:-}" ] || { echo "t_tools_daemon.sh needs the CAN environment: tests/hil/run.sh t_tools_daemon.sh"; exit 1; }
[ -x build/bin/contactd ] || { echo "build/bin/contactd is not built"; exit 1; }
exec "$PY" tests/unit/tools/check_monitor_daemon.py build/bin/contactd-monitor build/bin/contactd config/rig.yaml
