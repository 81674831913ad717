#!/usr/bin/env bash
# The bed carries real SocketCAN: classic and CAN FD frames written by one
# process arrive at another with the same IDs, flags and data and with kernel
# receive timestamps; can-utils' candump, an independent receiver, sees the
# same frames, and a frame from can-utils' cansend reaches our receiver.
set -euo pipefail
bin=build/bin/hil
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
n=$($bin/bed_can count)

candump -L vcan0 > "$w/candump.log" 2>/dev/null &
dpid=$!
$bin/bed_can rx vcan0 $((n + 1)) > "$w/rx.txt" 2> "$w/rx.err" &
rpid=$!
for _ in $(seq 50); do grep -q ready "$w/rx.err" 2>/dev/null && break; sleep 0.1; done
sleep 0.3   # candump has no ready signal; give it a moment to bind
$bin/bed_can tx vcan0 > "$w/tx.txt"
cansend vcan0 5A1#1122334455667788
echo "vcan0 5A1#1122334455667788" >> "$w/tx.txt"
wait $rpid || { cat "$w/rx.err"; echo "receiver failed"; exit 1; }
sleep 0.2; kill $dpid 2>/dev/null || true; wait $dpid 2>/dev/null || true

echo "sent $(wc -l < "$w/tx.txt") frames:"; cat "$w/tx.txt"
diff -u "$w/tx.txt" "$w/rx.txt" || { echo "receiver saw different frames"; exit 1; }
# candump -L prints "(sec.usec) iface frame"; compare without the time.
cut -d' ' -f2- "$w/candump.log" > "$w/candump.txt"
diff -u "$w/tx.txt" "$w/candump.txt" || { echo "candump saw different frames"; exit 1; }
grep -q '##' "$w/rx.txt" || { echo "no CAN FD frame in the set"; exit 1; }
echo "ok: $(wc -l < "$w/rx.txt") frames identical at our receiver and at candump, all kernel-timestamped"
