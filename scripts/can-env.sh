#!/usr/bin/env bash
# Runs a command on real SocketCAN, in a private network:
#
#   scripts/can-env.sh CMD [ARG...]
#
#  - host mode: the host kernel has vcan and we are root. CMD runs in a new
#    network namespace (unshare -n) with its own vcan0..vcan3 and loopback,
#    so nothing it sends can leave it.
#  - uml mode: otherwise Debian's user-mode Linux kernel is booted with the
#    host's files as its root; it loads the CAN modules and runs CMD inside
#    (its only network is loopback).
#  - neither: fail and say what to install. Never a silent skip.
#
# Inside: vcan0..vcan3 up (CAN FD MTU), loopback multicast routed, the
# environment variable CONTACTD_CANENV=host|uml, LCM_DEFAULT_URL with ttl=0,
# cwd = the repository. CMD's output is streamed to stdout (and kept in
# build/canenv/run.*/log); its exit status is returned.
#
# CONTACTD_CANENV_MODE=host|uml forces a mode; UML_MEM sets the kernel's memory.
set -u
[ $# -gt 0 ] || { echo "usage: scripts/can-env.sh CMD [ARG...]" >&2; exit 2; }
repo=$(cd "$(dirname "$0")/.." && pwd)
# One directory per run, so concurrent runs (two developers, two terminals)
# never mix their results.
mkdir -p "$repo/build/canenv"
dir=$(mktemp -d "$repo/build/canenv/run.XXXXXX")
: > "$dir/log"
printf '%q ' "$@" > "$dir/cmd"
# The user-mode kernel's init starts with an empty environment: hand over the
# caller's PATH, HOME and Python so tools resolve to the same programs inside.
{ printf 'export PATH=%q\n' "$PATH"; printf 'export HOME=%q\n' "${HOME:-/root}"
  [ -n "${PYTHON:-}" ] && printf 'export PYTHON=%q\n' "$PYTHON"
  [ -n "${WERROR:-}" ] && printf 'export WERROR=%q\n' "$WERROR"; } > "$dir/env"

host_has_vcan() {
  [ "$(id -u)" -eq 0 ] || return 1
  [ -d /sys/module/vcan ] || modprobe vcan 2>/dev/null || return 1
  unshare -n sh -c 'ip link add dev cdprobe0 type vcan' 2>/dev/null
}
uml_kernel() { command -v linux.uml 2>/dev/null; }

mode=${CONTACTD_CANENV_MODE:-}
if [ -z "$mode" ]; then
  if host_has_vcan; then mode=host
  elif [ -n "$(uml_kernel)" ] && [ -n "$(ls /usr/lib/uml/modules 2>/dev/null)" ]; then mode=uml
  else
    cat >&2 <<MSG
can-env: no way to reach real SocketCAN on this machine.
  The host kernel has no usable vcan (or we are not root), and the user-mode
  Linux kernel is not installed. Either:
    - load vcan and run as root (Debian: the linux-image package ships vcan.ko), or
    - install Debian's user-mode-linux and kmod packages (scripts/install-deps.sh does).
MSG
    exit 1
  fi
fi

t0=$(date +%s.%N)
case "$mode" in
host)
  echo "can-env: host kernel has vcan; running in a private network namespace"
  unshare -n "$repo/scripts/can-env-inside.sh" "$repo" "$dir" host 2>&1 | tee -a "$dir/log"
  ;;
uml)
  kernel=$(uml_kernel)
  echo "can-env: host kernel has no CAN; booting the user-mode kernel ($kernel)"
  # Its exit status says nothing (it can even abort while halting): the
  # result comes back through $dir/status.
  ( "$kernel" mem="${UML_MEM:-1536M}" rootfstype=hostfs rootflags=/ rw quiet \
      init="$repo/scripts/can-env-init.sh" CANENV_REPO="$repo" CANENV_DIR="$dir" \
      con=null con0=fd:0,fd:1 < /dev/null > "$dir/console" 2>&1 ) 2>>"$dir/console" &
  kpid=$!
  tail -n +1 -f --pid=$kpid "$dir/log" &
  tpid=$!
  wait $kpid
  sleep 0.2; kill $tpid 2>/dev/null; wait $tpid 2>/dev/null
  ;;
*) echo "can-env: unknown CONTACTD_CANENV_MODE '$mode' (host or uml)" >&2; exit 1 ;;
esac
t1=$(date +%s.%N)

if [ ! -s "$dir/status" ]; then
  echo "can-env: the environment ended without a result (see $dir/console)" >&2
  tail -n 20 "$dir/console" >&2 2>/dev/null
  exit 1
fi
awk -v m="$mode" -v a="$t0" -v b="$t1" 'BEGIN{printf "can-env: mode %s, %.1f s in all\n", m, b-a}'
exit "$(cat "$dir/status")"
