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
#
# CONTACTD_CANENV_ROOT=DIR (uml mode): the kernel boots DIR as its root with
# DIR's systemd as init instead of the host's files and can-env-init.sh (the
# service test's Debian root, tests/service/). A unit in DIR runs
# tests/service/bed-init.sh, which reads CANENV_REPO and CANENV_DIR from the
# kernel command line and does what can-env-init.sh does. Never the host's
# own root: systemd's boot would empty the host's /tmp.
#
# The user-mode kernel saves the vector registers of its processes in a buffer
# of fixed size (Debian's 6.1: 2696 bytes, up to PKRU) and the host refuses
# its writes when the host's XSAVE area is larger (AMX: 11008 bytes): it then
# panics at boot. There the kernel runs with tests/hil/bed_uml_xstate.c
# preloaded, which widens those writes and keeps each task's own state (see
# that file). CONTACTD_CANENV_XSTATE=auto|shim|none: auto (default) preloads
# it when the host's XSTATE regset is larger than that buffer, and boots once
# more with it if the kernel still dies of exactly that refusal.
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

UML_XSTATE_BUF=${CONTACTD_UML_XSTATE_BUF:-2696}   # what Debian's linux.uml 6.1 passes (the shim reports it as caller_len)
shim_so=$repo/build/lib/bed_uml_xstate.so
probe=$repo/build/bin/hil/bed_xstate

# The bed's own programs, built on demand: can-env runs before 'make all'
# when called by hand.
need_bed_tools() {
  [ -x "$probe" ] && [ -s "$shim_so" ] && return 0
  make -s -C "$repo" build/bin/hil/bed_xstate build/lib/bed_uml_xstate.so >&2 ||
    { echo "can-env: could not build the bed's XSTATE probe and shim (make build/bin/hil/bed_xstate build/lib/bed_uml_xstate.so)" >&2; return 1; }
}

# The host's XSTATE regset size in bytes (what a ptrace write must carry).
xstate_size() {
  need_bed_tools || return 1
  local out
  out=$("$probe" size) || { echo "can-env: cannot read the host's XSTATE size ($probe size failed)" >&2; return 1; }
  set -- $out
  echo "$2"
}

cpu_model() { sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1; }

# One line on why the user-mode kernel died, from its console.
uml_death() {
  local c=$dir/console panic cause
  panic=$(grep -a -m1 -o 'Kernel panic - not syncing: .*' "$c" 2>/dev/null)
  # The last complaint before the panic; linux.uml's boot always prints two
  # harmless ones (mmapper, ubd).
  cause=$(sed -n '/Kernel panic/q;p' "$c" 2>/dev/null | grep -a -iE 'failed|error' |
          grep -av 'mmapper_init\|ubd device' | tail -1)
  [ -z "${xsize:-}" ] && [ -x "$probe" ] && xsize=$("$probe" size 2>/dev/null | cut -d" " -f2)
  local what=${panic:-it ended without a result}
  [ -n "$cause" ] && what="$what (after: ${cause## })"
  local hint="see $c"
  if grep -q 'ptrace set fp regs failed' "$c" 2>/dev/null; then
    [ $shim = 1 ] && hint="the XSTATE shim was loaded and the host still refused; see $c" ||
      hint="try CONTACTD_CANENV_XSTATE=shim; see $c"
  elif grep -aq 'Out of memory\|oom-kill' "$c" 2>/dev/null; then hint="try a larger UML_MEM (now ${UML_MEM:-1536M}); see $c"
  fi
  echo "can-env: the user-mode kernel died: $what; CPU $(cpu_model), XSTATE ${xsize:-?} bytes, shim $([ $shim = 1 ] && echo on || echo off); $hint" >&2
}

boot_uml() {
  local pre=()
  if [ $shim = 1 ]; then
    need_bed_tools || exit 1
    pre=(env LD_PRELOAD="$shim_so" CONTACTD_XSTATE_STATS="$dir/xstate-stats")
  fi
  # Its exit status says nothing (it can even abort while halting): the
  # result comes back through $dir/status.
  local root=/ init=("init=$repo/scripts/can-env-init.sh")
  if [ -n "${CONTACTD_CANENV_ROOT:-}" ]; then
    root=$CONTACTD_CANENV_ROOT
    init=(init=/lib/systemd/systemd systemd.unit=multi-user.target systemd.firstboot=off
          systemd.show_status=false)
  fi
  ( "${pre[@]}" "$kernel" mem="${UML_MEM:-1536M}" rootfstype=hostfs rootflags="$root" rw quiet \
      "${init[@]}" CANENV_REPO="$repo" CANENV_DIR="$dir" \
      con=null con0=fd:0,fd:1 < /dev/null > "$dir/console" 2>&1 ) 2>>"$dir/console" &
  kpid=$!
  tail -n +1 -f --pid=$kpid "$dir/log" &
  tpid=$!
  wait $kpid 2>/dev/null
  sleep 0.2; kill $tpid 2>/dev/null; wait $tpid 2>/dev/null
}

mode=${CONTACTD_CANENV_MODE:-}
if [ -n "${CONTACTD_CANENV_ROOT:-}" ]; then
  [ "$(cd "$CONTACTD_CANENV_ROOT" 2>/dev/null && pwd -P)" != / ] && [ -x "$CONTACTD_CANENV_ROOT/lib/systemd/systemd" ] ||
    { echo "can-env: CONTACTD_CANENV_ROOT=$CONTACTD_CANENV_ROOT is not a root with systemd (and never the host's /)" >&2; exit 1; }
  mode=uml
fi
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
  xmode=${CONTACTD_CANENV_XSTATE:-auto}
  case "$xmode" in auto|shim|none) ;; *)
    echo "can-env: unknown CONTACTD_CANENV_XSTATE '$xmode' (auto, shim or none)" >&2; exit 1 ;; esac
  shim=0
  if [ "$xmode" = shim ]; then shim=1
  elif [ "$xmode" = auto ]; then
    xsize=$(xstate_size) || exit 1
    [ "$xsize" -gt "$UML_XSTATE_BUF" ] && shim=1
  fi
  echo "can-env: host kernel has no CAN; booting the user-mode kernel ($kernel)"
  boot_uml
  if [ ! -s "$dir/status" ] && [ $shim = 0 ] && [ "$xmode" = auto ] &&
     grep -q 'ptrace set fp regs failed' "$dir/console" 2>/dev/null; then
    echo "can-env: the user-mode kernel could not restore its processes' registers on this CPU; booting again with the XSTATE shim"
    shim=1
    mv "$dir/console" "$dir/console.first"
    : > "$dir/log"
    boot_uml
  fi
  ;;
*) echo "can-env: unknown CONTACTD_CANENV_MODE '$mode' (host or uml)" >&2; exit 1 ;;
esac
t1=$(date +%s.%N)

if [ ! -s "$dir/status" ]; then
  if [ "$mode" = uml ]; then uml_death
  else echo "can-env: the environment ended without a result (see $dir/log)" >&2; fi
  exit 1
fi
desc=$mode
if [ "$mode" = uml ]; then
  if [ $shim = 1 ]; then
    # caller_len=2696 short_len=... full_size=11008 ...
    st=$(tail -n 1 "$dir/xstate-stats" 2>/dev/null)
    cl=$(sed -n 's/.*caller_len=\([0-9]*\).*/\1/p' <<<"$st"); fs=$(sed -n 's/.*full_size=\([0-9]*\).*/\1/p' <<<"$st")
    desc="uml with the XSTATE shim (linux.uml's ${cl:-?}-byte register buffer widened to the host's ${fs:-?})"
  else desc="uml"; fi
fi
awk -v m="$desc" -v a="$t0" -v b="$t1" 'BEGIN{printf "can-env: mode %s, %.1f s in all\n", m, b-a}'
exit "$(cat "$dir/status")"
