#!/usr/bin/env bash
# make install honours DESTDIR and PREFIX: binaries, the systemd unit with
# the prefix substituted, the reference rig and the example configuration,
# and the example loads where it is installed.
set -u
cd "$(dirname "$0")/../.." || exit 1
dest=$(mktemp -d)
trap 'rm -rf "$dest" "$dest.sec"' EXIT
pass=0 fail=0
check() { if eval "$2"; then pass=$((pass+1)); else fail=$((fail+1)); echo "install: FAIL: $1"; fi; }

make -s install DESTDIR="$dest" PREFIX=/opt/cdtest > "$dest.log" 2>&1
check "make install succeeds" '[ $? -eq 0 ] || { cat "$dest.log"; false; }'
rm -f "$dest.log"
for b in contactd contactd-model contactd-dbc contactd-monitor contactd-replay contactd-command contactd-logger; do
  check "bin/$b installed executable" "[ -x '$dest/opt/cdtest/bin/$b' ]"
done
unit=$dest/opt/cdtest/lib/systemd/system/contactd.service
check "unit installed" "[ -f '$unit' ]"
check "unit ExecStart uses PREFIX" "grep -q '^ExecStart=/opt/cdtest/bin/contactd' '$unit'"
check "no @PREFIX@ left in the unit" "! grep -q '@PREFIX@' '$unit'"
# The unit's restrictions, read back (no systemd runs as PID 1 here, so they
# cannot be tried with systemd-run): each directive the hardening relies on.
for d in NoNewPrivileges=yes ProtectSystem=strict ProtectHome=yes PrivateTmp=yes PrivateDevices=yes \
         ProtectKernelModules=yes ProtectKernelLogs=yes ProtectKernelTunables=yes ProtectControlGroups=yes \
         ProtectClock=yes RestrictNamespaces=yes MemoryDenyWriteExecute=yes LockPersonality=yes \
         RestrictSUIDSGID=yes IPAddressDeny=any IPAddressAllow=localhost SystemCallArchitectures=native \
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
check "example configuration in DESTDIR/etc" "[ -f '$dest/etc/contactd/contactd.yaml.example' ]"
check "nothing outside DESTDIR's prefix and etc" "[ -z \"\$(cd '$dest' && ls -A | grep -v -e '^opt\$' -e '^etc\$')\" ]"
# The example, copied to its real name where it was installed, validates.
cp "$dest/etc/contactd/contactd.yaml.example" "$dest/etc/contactd/contactd.yaml"
check "installed example configuration validates (contactd --check)" \
  "build/bin/contactd --config '$dest/etc/contactd/contactd.yaml' --check --quiet > '$dest/check.out' 2>&1 || { cat '$dest/check.out'; false; }"
echo "install: $pass passed, $fail failed"
[ $fail -eq 0 ]
