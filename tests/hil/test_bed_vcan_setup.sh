#!/usr/bin/env bash
# vcan_setup.sh creates, brings up and deletes interfaces, sets txqueuelen,
# and running it twice changes nothing.
set -euo pipefail
./vcan_setup.sh up --txqueuelen 777 cdtest0 cdtest1
./vcan_setup.sh up --txqueuelen 777 cdtest0 cdtest1     # idempotent
for i in cdtest0 cdtest1; do
  ip -o link show "$i" | grep -q "qlen 777" || { ip link show "$i"; echo "$i: txqueuelen not set"; exit 1; }
  ip -o link show "$i" | grep -q "mtu 72"   || { echo "$i: not CAN FD capable"; exit 1; }
  ip -o link show "$i" | grep -q ",UP"     || { echo "$i: not up"; exit 1; }
done
[ "$(ip -o link show type vcan | grep -c cdtest)" -eq 2 ] || { echo "expected exactly two cdtest interfaces"; exit 1; }
./vcan_setup.sh down cdtest0 cdtest1
./vcan_setup.sh down cdtest0 cdtest1                      # absent ones are fine
! ip link show cdtest0 >/dev/null 2>&1 || { echo "cdtest0 still exists"; exit 1; }
err=$(mktemp)
if ./vcan_setup.sh up --txqueuelen x cdtest0 2> "$err"; then echo "bad txqueuelen accepted"; exit 1; fi
grep -q "expected a number" "$err" || { cat "$err"; exit 1; }
rm -f "$err"
echo "ok: create, idempotent re-run, txqueuelen, delete"
