#!/usr/bin/env bash
# The service test: contactd's unit and Debian package under a real systemd.
#
#   tests/service/run.sh DEB       the package and the unit (make check-service)
#   tests/service/run.sh --unit    the unit alone, on the host's root (make test)
#
# This machine's kernel has no CAN and no systemd runs as its PID 1, so the
# test boots Debian's user-mode Linux kernel (which has vcan) with a root
# file system that has systemd, and that systemd as init (scripts/can-env.sh
# with CONTACTD_CANENV_ROOT): the unit's CAN path and its systemd path are
# one run of one service. With a package, the root is
# a clean Debian (mmdebstrap, from the machine's Debian mirror) kept under
# build/service/ between runs; with --unit it is the host's own. Each run
# boots an overlay of it, so the root stays as it was.
#
# Prepared here: the package, `make install PREFIX=/usr/local` into a
# staging folder (copied into the root inside: what the same command puts on
# a robot PC), the simulated rig's CAN log. The checks: tests/service/inside.sh.
set -u
cd "$(dirname "$0")/../.." || exit 1
repo=$(pwd)
[ "$(id -u)" -eq 0 ] || { echo "service: needs root (an overlay mount, the bed's kernel)" >&2; exit 1; }
t0=$(date +%s)
mkdir -p "$repo/build/service"
if [ "${1:-}" = --unit ]; then
  # The unit alone: the host's own root as the bed's lower layer, every
  # change in a layer of this run's (in memory: a layer inside the lower
  # one's file system would overlap it), so the host's files, its /tmp
  # included, are never written. What an administrator enabled on the host
  # is left out (its .wants links removed in the upper layer): the bed boots
  # what Debian's systemd needs and the test's driver.
  deb=
  [ -x /lib/systemd/systemd ] || { echo "service: the host has no systemd to boot (/lib/systemd/systemd)" >&2; exit 1; }
  root=/
  layers=$(mktemp -d /dev/shm/contactd-service.XXXXXX) || exit 1
else
  deb=${1:?usage: tests/service/run.sh DEB | --unit}
  [ -s "$deb" ] || { echo "service: no package at $deb (make deb)" >&2; exit 1; }
  root=$(tests/service/root.sh "$repo/build/service" "$deb") || exit 1
  layers=
fi
t1=$(date +%s)

run=$(mktemp -d "$repo/build/service/run.XXXXXX")
merged=$run/root
cleanup() {
  # The bed kernel's helper processes can outlive its halt: those of this
  # run (their command line names its root) are ended before the unmount.
  local p left=()
  for p in /proc/[0-9]*; do
    tr '\0' ' ' < "$p/cmdline" 2>/dev/null | grep -qF "rootflags=$merged " && left+=("${p#/proc/}")
  done
  [ ${#left[@]} -gt 0 ] && { kill -9 "${left[@]}" 2>/dev/null; sleep 1; }
  mountpoint -q "$merged" && { umount "$merged" || umount -l "$merged"; }
  mountpoint -q "$merged" || rm -rf "$run"
  [ -n "$layers" ] && rm -rf "$layers"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
up=${layers:-$run}
mkdir -p "$up/upper" "$up/work" "$merged"
mount -t overlay overlay -o "lowerdir=$root,upperdir=$up/upper,workdir=$up/work" "$merged" ||
  { echo "service: cannot mount an overlay of $root" >&2; exit 1; }
if [ -z "$deb" ]; then
  for w in "$merged"/etc/systemd/system/*.wants; do
    [ -d "$w" ] && find "$w" -mindepth 1 -maxdepth 1 -delete
  done
fi

# The bed's driver: a unit of the root's own, not the project's. It powers
# the bed off however bed-init.sh ends.
mkdir -p "$merged/usr/lib/contactd-test-bed"
cp tests/service/bed-init.sh "$merged/usr/lib/contactd-test-bed/"
cat > "$merged/etc/systemd/system/contactd-test-bed.service" <<EOF
[Unit]
Description=the service test's driver (tests/service/bed-init.sh)
After=multi-user.target
[Service]
Type=oneshot
ExecStart=/usr/lib/contactd-test-bed/bed-init.sh
ExecStopPost=/bin/systemctl poweroff --no-block
StandardOutput=journal+console
EOF
ln -sf /etc/systemd/system/contactd-test-bed.service "$merged/etc/systemd/system/multi-user.target.wants/"
# No logins on the bed's consoles (six gettys are time the kernel lacks).
ln -sf /dev/null "$merged/etc/systemd/system/getty.target"

# What the checks inside need, in the run's folder (can-env makes it; its
# path is known only once can-env runs, so the files go to a staging folder
# that the test command copies from).
stage=$run/in
mkdir -p "$stage"
[ -n "$deb" ] && cp "$deb" "$stage/"
make -s install PREFIX=/usr/local DESTDIR="$stage/stage" > "$run/install.log" 2>&1 ||
  { cat "$run/install.log" >&2; echo "service: make install PREFIX=/usr/local failed" >&2; exit 1; }
mkdir -p "$stage/scenario"
build/bin/contactd-sim tests/scenarios/contact_ee.yaml --noise tests/scenarios/noise/low.yaml \
  --out "$stage/scenario" --no-samples > /dev/null || { echo "service: contactd-sim failed" >&2; exit 1; }

echo "service: root ready in $((t1 - t0)) s; booting the bed"
CONTACTD_CANENV_ROOT=$merged timeout --kill-after=20 "${CONTACTD_SERVICE_TIMEOUT:-1200}" \
  scripts/can-env.sh bash -c "cp -a '$stage/.' \"\$CONTACTD_CANENV_DIR/\" && tests/service/inside.sh"
rc=$?
echo "service: $(( $(date +%s) - t0 )) s in all (root $((t1 - t0)) s)"
exit $rc
