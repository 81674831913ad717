#!/usr/bin/env bash
# The HIL harness: runs tests/hil/t_*.sh (or the ones named) on real SocketCAN.
#
#  - host mode: the host kernel has vcan and we are root. The tests run in a
#    private network namespace (unshare -n) with their own vcan0..vcan3 and
#    loopback, so nothing they send can leave it.
#  - uml mode: otherwise, Debian's user-mode Linux kernel is booted with the
#    host's files as its root; it loads the CAN modules and runs the same
#    tests inside (its network has only loopback).
#  - neither: fail and say what to install. Never a silent skip.
#
# CONTACTD_HIL_MODE=host|uml forces a mode. UML_MEM sets the kernel's memory.
# Output goes to build/hil/log as well as stdout; exit status is the tests'.
set -u
repo=$(cd "$(dirname "$0")/../.." && pwd)
dir=$repo/build/hil
mkdir -p "$dir"
rm -f "$dir/status" "$dir/log" && : > "$dir/log"
printf '%s\n' "$@" > "$dir/tests"

host_has_vcan() {
  [ "$(id -u)" -eq 0 ] || return 1
  [ -d /sys/module/vcan ] || modprobe vcan 2>/dev/null || return 1
  unshare -n sh -c 'ip link add dev cdprobe0 type vcan' 2>/dev/null
}

uml_kernel() { command -v linux.uml 2>/dev/null || { [ -x /usr/bin/linux.uml ] && echo /usr/bin/linux.uml; }; }

mode=${CONTACTD_HIL_MODE:-}
if [ -z "$mode" ]; then
  if host_has_vcan; then mode=host
  elif [ -n "$(uml_kernel)" ] && [ -d "/usr/lib/uml/modules/$(uname -r 2>/dev/null)" -o -n "$(ls /usr/lib/uml/modules 2>/dev/null)" ]; then mode=uml
  else
    cat >&2 <<MSG
HIL: no way to run the hardware-in-the-loop tests on this machine.
  The host kernel has no usable vcan (or we are not root), and the user-mode
  Linux kernel is not installed. Either:
    - load vcan and run as root (Debian: the linux-image package ships vcan.ko), or
    - install Debian's user-mode-linux and kmod packages (scripts/install-deps.sh does).
HIL: 0 passed, 1 failed
MSG
    exit 1
  fi
fi

t0=$(date +%s.%N)
case "$mode" in
host)
  echo "HIL: host kernel has vcan; running in a private network namespace"
  unshare -n "$repo/tests/hil/inside.sh" "$repo" "$dir/status" "$@" 2>&1 | tee -a "$dir/log"
  ;;
uml)
  kernel=$(uml_kernel)
  echo "HIL: host kernel has no CAN; booting the user-mode kernel ($kernel)"
  # The kernel keeps its scratch files in TMPDIR; the console is unused.
  # Its exit status says nothing (it can even abort while halting): the
  # result comes back through $dir/status.
  ( "$kernel" mem="${UML_MEM:-1536M}" rootfstype=hostfs rootflags=/ rw quiet \
      init="$repo/tests/hil/uml-init.sh" HIL_REPO="$repo" HIL_DIR="$dir" \
      con=null con0=fd:0,fd:1 < /dev/null > "$dir/console" 2>&1 ) 2>>"$dir/console" &
  kpid=$!
  tail -n +1 -f --pid=$kpid "$dir/log" &
  tpid=$!
  wait $kpid
  sleep 0.2; kill $tpid 2>/dev/null; wait $tpid 2>/dev/null
  ;;
*) echo "HIL: unknown CONTACTD_HIL_MODE '$mode' (host or uml)" >&2; exit 1 ;;
esac
t1=$(date +%s.%N)

if [ ! -s "$dir/status" ]; then
  echo "HIL: the test environment ended without a result (see $dir/console)" >&2
  tail -n 20 "$dir/console" >&2 2>/dev/null
  exit 1
fi
awk -v m="$mode" -v a="$t0" -v b="$t1" 'BEGIN{printf "HIL: mode %s, %.1f s in all\n", m, b-a}'
exit "$(cat "$dir/status")"
