#!/usr/bin/env bash
# make install honours DESTDIR and PREFIX: binaries, the systemd unit with
# the prefix substituted, the sysusers entry, the reference rig and the
# example configuration, the docs and the LCM types; the example loads where
# it is installed; and a daemon built for another prefix (the plain make
# before this) is rebuilt, never installed looking in the wrong place.
set -u
cd "$(dirname "$0")/../.." || exit 1
dest=$(mktemp -d)
trap 'rm -rf "$dest" "$dest.sec"' EXIT
pass=0 fail=0
check() { if eval "$2"; then pass=$((pass+1)); else fail=$((fail+1)); echo "install: FAIL: $1"; fi; }

make -s install DESTDIR="$dest" PREFIX=/opt/cdtest > "$dest.log" 2>&1
check "make install succeeds" '[ $? -eq 0 ] || { cat "$dest.log"; false; }'
rm -f "$dest.log"
# The build before this one used the default PREFIX (/usr/local): the
# installed daemon must still be /opt/cdtest's.
check "installed contactd's default configuration is under its PREFIX (--help)" \
  "'$dest/opt/cdtest/bin/contactd' --help | grep -q ' /opt/cdtest/share/contactd/rig.yaml'"
if [ ! -e /etc/contactd/contactd.yaml ]; then
  check "installed contactd without a configuration names the paths it tried, under its PREFIX" \
    "'$dest/opt/cdtest/bin/contactd' --check 2>&1 | grep -q 'neither /etc/contactd/contactd.yaml nor /opt/cdtest/share/contactd/rig.yaml is readable'"
fi
for b in contactd contactd-model contactd-dbc contactd-monitor contactd-replay contactd-command contactd-logger; do
  check "bin/$b installed executable" "[ -x '$dest/opt/cdtest/bin/$b' ]"
done
unit=$dest/opt/cdtest/lib/systemd/system/contactd.service
check "unit installed" "[ -f '$unit' ]"
check "unit ExecStart uses PREFIX" "grep -q '^ExecStart=/opt/cdtest/bin/contactd' '$unit'"
check "no @PREFIX@ left in the unit" "! grep -q '@PREFIX@' '$unit'"
# The unit's restrictions, read back: each directive the hardening relies on
# (tests/service/ runs the unit under a real systemd).
for d in NoNewPrivileges=yes ProtectSystem=strict ProtectHome=yes PrivateTmp=yes PrivateDevices=yes \
         ProtectKernelModules=yes ProtectKernelLogs=yes ProtectKernelTunables=yes ProtectControlGroups=yes \
         ProtectClock=yes RestrictNamespaces=yes MemoryDenyWriteExecute=yes LockPersonality=yes \
         RestrictSUIDSGID=yes IPAddressDeny=any 'IPAddressAllow=localhost multicast 0.0.0.0/32' SystemCallArchitectures=native \
         'SystemCallFilter=@system-service' 'CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK' \
         'RestrictAddressFamilies=AF_CAN AF_INET AF_UNIX'; do
  check "unit: $d" "grep -qx '$d' '$unit'"
done
# systemd's own assessment of the installed unit: exposure at most 2.0 (its
# --threshold is in tenths); the figure is printed.
if command -v systemd-analyze >/dev/null; then
  check "unit: systemd-analyze security exposure <= 2.0" \
    "systemd-analyze security --offline=true --threshold=20 '$unit' > '$dest.sec' 2>&1; r=\$?; grep -a 'Overall exposure' '$dest.sec'; [ \$r -eq 0 ]"
else
  echo "install: systemd-analyze not installed: the unit's exposure was NOT assessed"
fi
for f in rig.yaml rig.urdf rig.dbc rig-protocol.md LICENSE.panda; do
  check "share/contactd/$f" "[ -f '$dest/opt/cdtest/share/contactd/$f' ]"
done
# The device profiles, file for file as in the tree.
for f in config/profiles/*/*; do
  check "share/contactd/${f#config/}" "cmp -s '$f' '$dest/opt/cdtest/share/contactd/${f#config/}'"
done
check "sysusers entry lib/sysusers.d/contactd.conf" "grep -q '^u contactd ' '$dest/opt/cdtest/lib/sysusers.d/contactd.conf'"
check "unit Documentation= is the installed docs/service.md" \
  "grep -qx 'Documentation=file:///opt/cdtest/share/doc/contactd/docs/service.md' '$unit' && [ -f '$dest/opt/cdtest/share/doc/contactd/docs/service.md' ]"
check "README installed beside the docs" "[ -f '$dest/opt/cdtest/share/doc/contactd/README.md' ]"
check "LCM types for Python" "[ -f '$dest/opt/cdtest/lib/python3/dist-packages/contactd/status_t.py' ]"
check "LCM types for Java" "unzip -l '$dest/opt/cdtest/share/java/contactd-lcmtypes.jar' 2>/dev/null | grep -q 'contactd/status_t.class' || jar tf '$dest/opt/cdtest/share/java/contactd-lcmtypes.jar' | grep -q 'contactd/status_t.class'"
check "example configuration in DESTDIR/etc" "[ -f '$dest/etc/contactd/contactd.yaml.example' ]"
check "nothing outside DESTDIR's prefix and etc" "[ -z \"\$(cd '$dest' && ls -A | grep -v -e '^opt\$' -e '^etc\$')\" ]"
# The example, copied to its real name where it was installed, validates.
cp "$dest/etc/contactd/contactd.yaml.example" "$dest/etc/contactd/contactd.yaml"
check "installed example configuration validates (contactd --check)" \
  "build/bin/contactd --config '$dest/etc/contactd/contactd.yaml' --check --quiet > '$dest/check.out' 2>&1 || { cat '$dest/check.out'; false; }"
echo "install: $pass passed, $fail failed"
[ $fail -eq 0 ]
