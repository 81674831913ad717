#!/usr/bin/env bash
# Error frames from the kernel become bus state and counters: error frames
# written by can-utils' cansend on vcan0 (CAN_ERR_FLAG ids, as a controller
# driver would report them) move cd_bus through warning, passive, bus-off and
# back to error-active on a restart; the error counters are taken over.
set -euo pipefail
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
build/bin/hil/drivers_hil recover vcan0 --ms 60000 > "$w/out" 2> "$w/err" &
pid=$!
wait_for() {  # N PATTERN: until N lines of the helper's output match (10 s at most)
  for _ in $(seq 200); do
    [ "$(grep -c -- "$2" "$w/out" 2>/dev/null || true)" -ge "$1" ] && return 0
    sleep 0.05
  done
  cat "$w/out"; echo "timed out waiting for $1 x '$2'"; exit 1
}
wait_for 1 '^state error-active'
cansend vcan0 20000004#0004000000000000   # controller: rx warning
wait_for 1 '^state error-warning'
cansend vcan0 20000204#0020000000008805   # controller: tx passive, TEC 136, REC 5
wait_for 1 '^state error-passive'
cansend vcan0 20000040#0000000000000000   # bus-off
wait_for 1 '^state bus-off'
cansend vcan0 20000100#0000000000000000   # restarted
wait_for 2 '^state error-active'
cansend vcan0 123#AB                      # data still flows
wait_for 1 'rx .* 123#AB'
cansend vcan0 7EF#00
wait $pid
cat "$w/out"
expect=("state error-warning" "state error-passive" "state bus-off" "state error-active")
for e in "${expect[@]}"; do grep -q "^$e" "$w/out" || { echo "missing transition: $e"; exit 1; }; done
order=$(grep '^state' "$w/out" | cut -d' ' -f2 | tr '\n' ' ')
[ "$order" = "error-active error-warning error-passive bus-off error-active " ] || { echo "transitions out of order: $order"; exit 1; }
grep -q 'rx .* 123#AB' "$w/out" || { echo "data frame not received"; exit 1; }
grep -q 'err=4 .* busoff=1 passive=1 warning=1 restarted=1 tec=136 rec=5 state=error-active' "$w/out" ||
  { echo "error counters wrong"; exit 1; }
echo "ok: error frames drove cd_bus through warning, passive, bus-off and restart"
