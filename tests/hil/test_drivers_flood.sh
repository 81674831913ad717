#!/usr/bin/env bash
# A cangen flood is drained without losing count: every frame cangen sent
# (it polls on ENOBUFS, so all N are sent) is either received by cd_bus_drain
# or counted as dropped by the kernel (SO_RXQ_OVFL).  Run twice: draining
# fast, and draining slowly into a small receive buffer so drops must occur.
set -euo pipefail
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
bin=build/bin/hil/drivers_hil
N=20000
run() { # label, extra drivers_hil args
  local label=$1; shift
  $bin rx vcan2 --all --fd --quiet --n $N --ms 60000 "$@" > "$w/$label" 2> "$w/$label.err" &
  local pid=$!
  for _ in $(seq 100); do grep -q ready "$w/$label.err" 2>/dev/null && break; sleep 0.05; done
  cangen vcan2 -g 0 -p 10 -m -n $N
  wait $pid
  local stats rx drops
  stats=$(grep '^stats' "$w/$label")
  rx=$(sed 's/.* rx=\([0-9]*\).*/\1/' <<<"$stats")
  drops=$(sed 's/.* drops=\([0-9]*\).*/\1/' <<<"$stats")
  echo "$label: sent $N, received $rx, dropped by the kernel $drops"
  [ $((rx + drops)) -eq $N ] || { echo "$label: $((N - rx - drops)) frames unaccounted for"; cat "$w/$label.err"; exit 1; }
  if grep -q 'frame without timestamp' "$w/$label.err"; then echo "$label: frames without timestamp"; exit 1; fi
  echo "$rx $drops"
}
fast=$(run fast | tee /dev/stderr | tail -1)
slow=$(run slow --rcvbuf 4096 --slow-us 2000 | tee /dev/stderr | tail -1)
[ "${slow#* }" -gt 0 ] || { echo "slow drain into a 4 KiB buffer dropped nothing: overflow counting untested"; exit 1; }
echo "ok: flood of $N frames accounted for exactly (fast: rx/drops $fast; slow: rx/drops $slow)"
