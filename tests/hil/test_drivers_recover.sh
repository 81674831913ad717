#!/usr/bin/env bash
# A bus taken down and up recovers without the process exiting: the drain
# reports it, transmit failures while down are counted, the bus is reopened
# with back-off when the interface returns, and frames flow again.  The same
# for an interface that is deleted and created again (new ifindex).
set -euo pipefail
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
bin=build/bin/hil/drivers_hil

# Opening: a missing interface and an FD request on a classic-only one are
# refused with their reasons.
if $bin rx nosuchcan0 --n 1 --ms 100 2> "$w/e1"; then echo "opened a missing interface"; exit 1; fi
grep -q 'No such device' "$w/e1" || { cat "$w/e1"; echo "missing interface: wrong reason"; exit 1; }
ip link add dev vcan9 type vcan && ip link set vcan9 mtu 16 && ip link set vcan9 up   # classic only
if $bin rx vcan9 --fd --n 1 --ms 100 2> "$w/e2"; then echo "FD opened on a classic-only interface"; exit 1; fi
grep -q 'not supported' "$w/e2" || { cat "$w/e2"; echo "classic-only interface: wrong reason"; exit 1; }
ip link del vcan9

# wait_for N PATTERN: until the helper's output has N lines matching PATTERN (10 s at most)
wait_for() {
  for _ in $(seq 200); do
    [ "$(grep -c -- "$2" "$w/out" 2>/dev/null || true)" -ge "$1" ] && return 0
    sleep 0.05
  done
  cat "$w/out"; echo "timed out waiting for $1 x '$2'"; exit 1
}

$bin recover vcan1 --ms 60000 > "$w/out" 2> "$w/err" &
pid=$!
wait_for 1 '^state error-active'
cansend vcan1 123#01
wait_for 1 'rx .* 123#01'
ip link set vcan1 down
wait_for 1 '^state down'
sleep 0.1                       # transmits while down are refused and counted
ip link set vcan1 up
wait_for 2 '^state error-active'
cansend vcan1 123#02
wait_for 1 'rx .* 123#02'
ip link del vcan1
wait_for 2 '^state down'
sleep 0.1
ip link add dev vcan1 type vcan && ip link set vcan1 mtu 72 && ip link set vcan1 up
wait_for 3 '^state error-active'
cansend vcan1 123#03
wait_for 1 'rx .* 123#03'
cansend vcan1 7EF#00
wait $pid
cat "$w/out"
stats=$(grep '^stats' "$w/out")
down=$(sed 's/.* down=\([0-9]*\).*/\1/' <<<"$stats")
reopens=$(sed 's/.* reopens=\([0-9]*\).*/\1/' <<<"$stats")
unsent=$(sed 's/.* unsent=\([0-9]*\).*/\1/' <<<"$stats")
[ "$down" -eq 2 ] && [ "$reopens" -eq 2 ] || { echo "expected 2 down events and 2 reopens"; exit 1; }
[ "$unsent" -gt 0 ] || { echo "transmits while down were not counted as unsent"; exit 1; }
grep -q 'state=error-active' <<<"$stats" || { echo "bus did not end error-active"; exit 1; }
echo "ok: down/up and delete/create both recovered ($down outages, $reopens reopens, $unsent transmits counted unsent)"
