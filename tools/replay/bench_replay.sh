#!/usr/bin/env bash
# Benchmark of contactd-replay's pacing on this host (no CAN needed): a
# simulated 8 kHz log (4 frames per 125 us tick) is paced with --dry-run, so
# the figures are the wake-up error of absolute clock_nanosleep deadlines
# alone, under SCHED_FIFO when permitted. Writes DIR/replay_pacing.json.
#   bench_replay.sh DIR
set -euo pipefail
dir=${1:?usage: bench_replay.sh DIR}
mkdir -p "$dir"
bin=build/bin
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$bin/contactd-sim tests/scenarios/free_motion.yaml --duration 1.0 --out "$tmp" --no-samples 2>/dev/null
rt=()
if chrt -f 1 true 2>/dev/null; then rt=(--rt 80); fi
$bin/contactd-replay "$tmp/can.log" --dry-run --loops 5 "${rt[@]}" --json "$dir/replay_pacing.json" | head -2
python3 - "$dir/replay_pacing.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"replay pacing (dry run, {s['wakeups']} wake-ups at 125 us): late p50 {s['late_p50_us']:.1f} us, "
      f"p99 {s['late_p99_us']:.1f} us, max {s['late_max_us']:.1f} us, mean {s['late_mean_us']:.1f} us; "
      f"{s['frames'] / s['wall_s']:.0f} frames/s")
PY
