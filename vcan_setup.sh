#!/usr/bin/env bash
# Creates, brings up or deletes virtual CAN interfaces.
#
#   vcan_setup.sh [up] IFACE...      create (if absent) and bring up, CAN FD MTU
#   vcan_setup.sh down IFACE...      delete (absent ones are fine)
#   vcan_setup.sh --config FILE      bring up every iface the YAML's buses name
#
# Options: --txqueuelen N (default 1000; an 8 kHz replay bursts), --classic
# (MTU 16, classic frames only). Idempotent: running it twice changes nothing.
set -euo pipefail

action=up txq=1000 mtu=72 ifaces=()
die() { echo "vcan_setup: $*" >&2; exit 1; }

while [ $# -gt 0 ]; do
  case "$1" in
    up|down) action=$1 ;;
    --txqueuelen) [ $# -ge 2 ] || die "--txqueuelen needs a number"; txq=$2; shift ;;
    --classic) mtu=16 ;;
    --config)
      [ $# -ge 2 ] || die "--config needs a file"
      [ -r "$2" ] || die "$2: cannot read"
      # The buses section names interfaces as `iface: NAME`.
      mapfile -t found < <(sed -n 's/^[[:space:]-]*iface:[[:space:]]*\([A-Za-z0-9_.-]*\).*/\1/p' "$2" | sort -u)
      [ ${#found[@]} -gt 0 ] || die "$2: no 'iface:' entries found under buses"
      ifaces+=("${found[@]}"); shift ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    -*) die "unknown option $1" ;;
    *) ifaces+=("$1") ;;
  esac
  shift
done
[ ${#ifaces[@]} -gt 0 ] || die "no interface named (usage: vcan_setup.sh [up|down] IFACE...)"
[[ "$txq" =~ ^[0-9]+$ ]] || die "--txqueuelen: expected a number, got '$txq'"

if [ "$action" = up ] && [ ! -d /sys/module/vcan ]; then
  modprobe vcan 2>/dev/null || true
  [ -d /sys/module/vcan ] || die "the vcan kernel module is not available on this kernel ($(uname -r)).
  Install your distribution's kernel modules (Debian: linux-image-$(uname -r) ships vcan.ko),
  or run the tests through the user-mode kernel: tests/hil/run.sh does this by itself."
fi

for i in "${ifaces[@]}"; do
  if [ "$action" = down ]; then
    ip link show "$i" >/dev/null 2>&1 && ip link del dev "$i"
    continue
  fi
  if ! ip link show "$i" >/dev/null 2>&1; then
    ip link add dev "$i" type vcan || die "$i: could not create (need root or CAP_NET_ADMIN)"
  fi
  ip link set dev "$i" down
  ip link set dev "$i" mtu "$mtu" txqueuelen "$txq"
  ip link set dev "$i" up
done
