#!/bin/bash
# Inside the service test's bed (scripts/can-env.sh with CONTACTD_CANENV_ROOT:
# the user-mode kernel booted on a Debian root, its systemd as PID 1), run by
# the root's contactd-test-bed.service once multi-user.target is reached: what
# can-env-init.sh does for the other HIL tests, then can-env-inside.sh, then
# power off. Everything here stands for what a robot PC has and the test
# machine lacks (CAN modules of the bed's kernel, the vcan interfaces).
set -u
for w in $(cat /proc/cmdline); do
  case $w in CANENV_REPO=*|CANENV_DIR=*) export "${w?}" ;; esac
done
fail() { echo "service bed: $*" >> "$CANENV_DIR/log"; echo 1 > "$CANENV_DIR/status"; systemctl poweroff --no-block; exit 1; }
# The repository read-only, this run's folder writable, at the host's paths.
mkdir -p "$CANENV_REPO" && mount -r -t hostfs none "$CANENV_REPO" -o "$CANENV_REPO" ||
  { echo "service bed: cannot mount $CANENV_REPO" > /dev/console; systemctl poweroff --no-block; exit 1; }
mount -t hostfs none "$CANENV_DIR" -o "$CANENV_DIR" || { echo "service bed: cannot mount $CANENV_DIR" > /dev/console; systemctl poweroff --no-block; exit 1; }
# The bed kernel's CAN modules (Debian's user-mode-linux package, on the host).
m=/usr/lib/uml/modules
mkdir -p $m && mount -r -t hostfs none $m -o $m || fail "cannot mount the host's $m"
k=$m/$(uname -r)/kernel
for f in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  insmod "$k/$f" || fail "insmod $f failed"
done
"$CANENV_REPO/scripts/can-env-inside.sh" "$CANENV_REPO" "$CANENV_DIR" uml >> "$CANENV_DIR/log" 2>&1
sync
systemctl poweroff --no-block
