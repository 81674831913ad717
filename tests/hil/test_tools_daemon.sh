#!/usr/bin/env bash
# contactd-monitor against the real daemon running live on the vcan buses (no
# traffic): its snapshot describes the daemon's configuration, and the final
# STOPPED status reaches it on SIGTERM. Needs SocketCAN: only in the CAN bed.
. "$(dirname "$0")/../unit/tools/env.sh"
[ -n "${CONTACTD_CANENV:-}" ] || { echo "test_tools_daemon.sh needs the CAN environment: tests/hil/run.sh test_tools_daemon.sh"; exit 1; }
[ -x build/bin/contactd ] || { echo "build/bin/contactd is not built"; exit 1; }
config=config/rig.yaml
# In the user-mode kernel's single slow CPU an overrunning SCHED_FIFO loop
# starves the monitor and the kernel's packet processing (the final status
# can be lost): there the daemon runs with rt.priority 0, as in the other
# HIL tests and the demo.
if [ "$CONTACTD_CANENV" = uml ]; then
  w=$(mktemp -d); trap 'rm -rf "$w"' EXIT
  config=$w/rig.yaml
  sed -e "s|^  urdf: rig.urdf|  urdf: $PWD/config/rig.urdf|" -e "s|^dbc: rig.dbc|dbc: $PWD/config/rig.dbc|" \
      -e '/^rt:/,/^[a-z]/s/^  priority: *[0-9]*/  priority: 0/' config/rig.yaml > "$config"
fi
"$PY" tests/unit/tools/check_monitor_daemon.py build/bin/contactd-monitor build/bin/contactd "$config"
