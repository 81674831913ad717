#!/usr/bin/env bash
# LCM works in the bed: a subscriber receives every message a publisher in
# another process sends, over loopback multicast with ttl=0.
set -euo pipefail
case "${LCM_DEFAULT_URL:-}" in *ttl=0*) ;; *) echo "LCM_DEFAULT_URL must carry ttl=0, got '${LCM_DEFAULT_URL:-}'"; exit 1 ;; esac
bin=build/bin/hil
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
$bin/bed_lcm sub HIL_BED 5 > "$w/sub.txt" 2> "$w/sub.err" &
spid=$!
for _ in $(seq 50); do grep -q ready "$w/sub.err" 2>/dev/null && break; sleep 0.1; done
$bin/bed_lcm pub HIL_BED 5
wait $spid || { cat "$w/sub.err"; exit 1; }
sort "$w/sub.txt" > "$w/got.txt"
printf 'HIL_BED msg-%d\n' 0 1 2 3 4 > "$w/want.txt"
diff -u "$w/want.txt" "$w/got.txt"
echo "ok: 5 of 5 LCM messages received"
