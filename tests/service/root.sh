#!/usr/bin/env bash
# A clean Debian root for the service test, made by mmdebstrap from the
# machine's Debian mirror and kept under build/ between runs:
#
#   tests/service/root.sh DIR DEB      -> DIR/root-KEY (printed)
#
# Debian 12 with systemd and what the test drives it with (ip, insmod, jq),
# and nothing of contactd: the package's dependencies are only downloaded
# into apt's cache (with the package lists), so that `apt install ./DEB`
# inside the bed, which has no network, resolves and installs them itself.
# The root is made again when the package's Depends, this script or the
# mirror's configuration change (KEY, a hash of them).
set -euo pipefail
dir=${1:?usage: root.sh DIR DEB} deb=${2:?usage: root.sh DIR DEB}
sources=/etc/apt/sources.list.d/debian.sources
[ -r $sources ] || sources=/etc/apt/sources.list
command -v mmdebstrap >/dev/null || { echo "service root: mmdebstrap is missing (scripts/install-deps.sh installs it)" >&2; exit 1; }
include=systemd,iproute2,kmod,jq
depends=$(dpkg-deb -f "$deb" Depends)
key=$( { echo "$include"; echo "$depends"; cat "$0" "$sources"; } | sha256sum | cut -c1-16)
# One root per key, so a run booting an older one (another terminal) keeps
# it; roots of other keys that no overlay uses any more are removed.
root=$dir/root-$key
mkdir -p "$dir"
exec 9> "$dir/root.lock"
flock 9
if [ -x "$root/lib/systemd/systemd" ] && [ -f "$root.ok" ]; then
  echo "$root"; exit 0
fi
mkdir -p "$dir"
for old in "$dir"/root-*; do
  [ -d "$old" ] && [ "$old" != "$root" ] || continue
  grep -q "lowerdir=$old[,:]" /proc/mounts || rm -rf "$old" "$old.ok"
done
rm -rf "$root" "$root.ok"
t0=$(date +%s)
cp "$deb" "$dir/probe.deb"
# Lists and cache stay (the bed installs offline from them); what
# `apt install` takes by default (the Recommends too) is downloaded.
if ! mmdebstrap --variant=apt --include="$include" \
     --skip=cleanup/apt/lists --skip=cleanup/apt/cache \
     --customize-hook="copy-in $dir/probe.deb /tmp" \
     --customize-hook='chroot "$1" apt-get install -y -q -o APT::Install-Recommends=true --download-only /tmp/probe.deb' \
     --customize-hook='rm -f "$1/tmp/probe.deb"' \
     bookworm "$root" "$sources" > "$dir/mmdebstrap.log" 2>&1; then
  tail -20 "$dir/mmdebstrap.log" >&2
  echo "service root: mmdebstrap failed (log: $dir/mmdebstrap.log)" >&2
  rm -rf "$root"; exit 1
fi
rm -f "$dir/probe.deb"
touch "$root.ok"
echo "service root: made $root in $(( $(date +%s) - t0 )) s" >&2
echo "$root"
