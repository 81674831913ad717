#!/bin/sh
# init (PID 1) of the user-mode kernel scripts/can-env.sh boots: mounts what
# programs need, loads the CAN modules, runs can-env-inside.sh, then halts.
# The kernel's own exit status is always 0, so the result goes through a file.
# CANENV_REPO and CANENV_DIR come from the kernel command line (the kernel
# hands unknown KEY=value words to init as environment).
PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
export PATH
mount -t proc proc /proc
mount -t sysfs sys /sys
# /tmp stays the host's: the repository may live there. The host's /dev seen
# through hostfs is only its static skeleton: give the kernel its own, with
# the links bash's process substitution needs.
mountpoint -q /dev || mount -t devtmpfs dev /dev
ln -sf /proc/self/fd /dev/fd
ln -sf /proc/self/fd/0 /dev/stdin
ln -sf /proc/self/fd/1 /dev/stdout
ln -sf /proc/self/fd/2 /dev/stderr
mkdir -p /dev/shm /dev/pts
mount -t tmpfs shm /dev/shm
mount -t devpts devpts /dev/pts
hostname contactd-canenv
m=/usr/lib/uml/modules/$(uname -r)/kernel
# can-bcm: the kernel's cyclic sender, which python-can's periodic sends
# (the CANopen device simulators' heartbeats) use.
for k in net/can/can.ko net/can/can-raw.ko net/can/can-bcm.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  insmod "$m/$k" || { echo "can-env: insmod $k failed" >> "$CANENV_DIR/log"; echo 1 > "$CANENV_DIR/status"; halt -f; }
done
"$CANENV_REPO/scripts/can-env-inside.sh" "$CANENV_REPO" "$CANENV_DIR" uml >> "$CANENV_DIR/log" 2>&1
sync
halt -f
