#!/usr/bin/env bash
# make deb: builds the Debian package from a copy of this tree (the files git
# knows of, as they are in the work tree) with dpkg-buildpackage, so neither
# a developer's build/ nor their PREFIX gets into it.
#   scripts/make-deb.sh OUTDIR     -> OUTDIR/contactd_VERSION_ARCH.deb
set -euo pipefail
out=${1:?usage: scripts/make-deb.sh OUTDIR}
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
for t in dpkg-buildpackage dh git; do
  command -v $t >/dev/null || { echo "make-deb: $t is missing (scripts/install-deps.sh installs it)" >&2; exit 1; }
done
version=$(dpkg-parsechangelog -l debian/changelog -S Version)
arch=$(dpkg --print-architecture)
mkdir -p "$out"
out=$(cd "$out" && pwd)
# dpkg-buildpackage writes the package beside the source tree: OUTDIR.
src=$out/contactd-$version
rm -rf "$src" "$out"/contactd_*
mkdir -p "$src"
git ls-files -co --exclude-standard -z | while IFS= read -r -d '' f; do
  [ -e "$f" ] && printf '%s\0' "$f"; done | tar --null -T - -cf - | tar -xf - -C "$src"
t0=$(date +%s)
( cd "$src" && DEB_BUILD_OPTIONS="parallel=${JOBS:-$(nproc)}" \
    dpkg-buildpackage -b -uc -us > "$out/build.log" 2>&1 ) ||
  { tail -40 "$out/build.log" >&2; echo "make-deb: dpkg-buildpackage failed (log: $out/build.log)" >&2; exit 1; }
deb=$out/contactd_${version}_${arch}.deb
[ -s "$deb" ] || { echo "make-deb: dpkg-buildpackage did not write $deb" >&2; exit 1; }
rm -rf "$src"
echo "make-deb: $deb ($(( $(date +%s) - t0 )) s)"
