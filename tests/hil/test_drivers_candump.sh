#!/usr/bin/env bash
# cd_bus and candump see the same traffic, and cd_candump_parse reads what
# can-utils writes: a mixed cangen stream (classic, extended, FD, BRS, ESI,
# remote frames) is logged by candump -L and received by cd_bus_drain at the
# same time; candump's log, parsed and re-formatted by contactd, equals
# contactd's own log line for line -- ids, flags, data and kernel timestamps.
set -euo pipefail
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
bin=build/bin/hil/drivers_hil
N=400
candump -L vcan3 > "$w/candump.log" 2>/dev/null &
cpid=$!
$bin rx vcan3 --all --fd --n $N --ms 60000 > "$w/ours" 2> "$w/err" &
pid=$!
for _ in $(seq 100); do grep -q ready "$w/err" 2>/dev/null && break; sleep 0.05; done
sleep 0.3   # candump has no ready signal
cangen vcan3 -m -g 1 -n $N
wait $pid
sleep 0.3; kill $cpid 2>/dev/null || true; wait $cpid 2>/dev/null || true
grep -v '^stats' "$w/ours" > "$w/ours.log"
$bin parse "$w/candump.log" > "$w/theirs.log"
[ "$(wc -l < "$w/ours.log")" -eq $N ] || { echo "cd_bus received $(wc -l < "$w/ours.log") of $N frames"; exit 1; }
diff -u "$w/theirs.log" "$w/ours.log" > "$w/diff" || { head -40 "$w/diff"; echo "candump and cd_bus disagree"; exit 1; }
kinds=$(awk '{print $3}' "$w/ours.log" | sed -E 's/^[0-9A-F]{8}#.*/ext/; s/^[0-9A-F]{3}##.*/fd/; s/^[0-9A-F]{3}#R.*/rtr/; s/^[0-9A-F]{3}#.*/std/' | sort | uniq -c | tr '\n' ' ')
echo "ok: $N frames identical in candump's log and cd_bus's (kinds: $kinds)"
