#!/usr/bin/env bash
# make install honours DESTDIR and PREFIX: binaries, the systemd unit with
# the prefix substituted, the reference rig and the example configuration,
# and the example loads where it is installed.
set -u
cd "$(dirname "$0")/../.." || exit 1
dest=$(mktemp -d)
trap 'rm -rf "$dest"' EXIT
pass=0 fail=0
check() { if eval "$2"; then pass=$((pass+1)); else fail=$((fail+1)); echo "install: FAIL: $1"; fi; }

make -s install DESTDIR="$dest" PREFIX=/opt/cdtest > "$dest.log" 2>&1
check "make install succeeds" '[ $? -eq 0 ] || { cat "$dest.log"; false; }'
rm -f "$dest.log"
for b in contactd contactd-model contactd-dbc contactd-monitor contactd-replay; do
  check "bin/$b installed executable" "[ -x '$dest/opt/cdtest/bin/$b' ]"
done
unit=$dest/opt/cdtest/lib/systemd/system/contactd.service
check "unit installed" "[ -f '$unit' ]"
check "unit ExecStart uses PREFIX" "grep -q '^ExecStart=/opt/cdtest/bin/contactd' '$unit'"
check "no @PREFIX@ left in the unit" "! grep -q '@PREFIX@' '$unit'"
for f in rig.yaml rig.urdf rig.dbc rig-protocol.md LICENSE.panda; do
  check "share/contactd/$f" "[ -f '$dest/opt/cdtest/share/contactd/$f' ]"
done
check "example configuration in DESTDIR/etc" "[ -f '$dest/etc/contactd/contactd.yaml.example' ]"
check "nothing outside DESTDIR's prefix and etc" "[ -z \"\$(cd '$dest' && ls -A | grep -v -e '^opt\$' -e '^etc\$')\" ]"
# The example, copied to its real name where it was installed, validates.
cp "$dest/etc/contactd/contactd.yaml.example" "$dest/etc/contactd/contactd.yaml"
check "installed example configuration validates (contactd --check)" \
  "build/bin/contactd --config '$dest/etc/contactd/contactd.yaml' --check --quiet > '$dest/check.out' 2>&1 || { cat '$dest/check.out'; false; }"
echo "install: $pass passed, $fail failed"
[ $fail -eq 0 ]
