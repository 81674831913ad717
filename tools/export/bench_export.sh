#!/usr/bin/env bash
# Benchmark (make bench): contactd-export on a 30 s log (the demo's
# multi-contact scenario run for 30 s: 240 000 residuals at 8 kHz, 230 MB),
# MCAP with the meshes and without, and the Rerun recording: wall and CPU
# time of the whole process (Python's start included) against the log's
# length (goal: 50 times real time for the MCAP). Writes DIR/export.json.
#   bench_export.sh DIR
set -euo pipefail
dir=${1:?usage: bench_export.sh DIR}
cd "$(dirname "$0")/../.."
mkdir -p "$dir"
out=$(cd "$dir" && pwd)/export.json
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
build/bin/contactd-sim tests/scenarios/multi_contact.yaml --duration 30 --out "$tmp" --no-samples >/dev/null 2>&1
build/bin/contactd --config config/rig.yaml --replay "$tmp/can.log" --lcm-log "$tmp/30s.lcm" --quiet
run() {   # NAME ARGS...: one timed run, "NAME wall user sys" appended to $tmp/times
  local name=$1; shift
  /usr/bin/time -f "$name %e %U %S" -a -o "$tmp/times" build/bin/contactd-export "$tmp/30s.lcm" "$@" >/dev/null
}
for i in 1 2 3; do
  run mcap --mcap "$tmp/a.mcap"
  run mcap_no_meshes --mcap "$tmp/b.mcap" --no-meshes
done
run rrd --rrd "$tmp/c.rrd"
build/tools/python3 - "$tmp" "$out" <<'PY'
import json, os, sys
tmp, out = sys.argv[1:3]
runs = {}
for line in open(os.path.join(tmp, "times")):
    name, wall, user, sys_ = line.split()
    runs.setdefault(name, []).append((float(wall), float(user) + float(sys_)))
log_s = 30.0
res = {"log_s": log_s, "log_bytes": os.path.getsize(os.path.join(tmp, "30s.lcm"))}
for name, rr in runs.items():
    rr.sort()
    wall, cpu = rr[len(rr) // 2]          # the median run by wall time
    res[name] = {"wall_s": wall, "cpu_s": cpu, "x_real_time": log_s / wall, "x_real_time_cpu": log_s / cpu,
                 "runs": len(rr)}
res["mcap_bytes"] = os.path.getsize(os.path.join(tmp, "a.mcap"))
res["mcap_no_meshes_bytes"] = os.path.getsize(os.path.join(tmp, "b.mcap"))
res["rrd_bytes"] = os.path.getsize(os.path.join(tmp, "c.rrd"))
json.dump(res, open(out, "w"), indent=1)
for name in ("mcap", "mcap_no_meshes", "rrd"):
    r = res[name]
    print(f"contactd-export --{name.replace('_no_meshes', ' --no-meshes')}, 30 s log: {r['wall_s']:.2f} s wall "
          f"({r['x_real_time']:.0f}x real time), {r['cpu_s']:.2f} s CPU ({r['x_real_time_cpu']:.0f}x)")
print(f"  sizes: MCAP {res['mcap_bytes'] / 1e6:.1f} MB (meshes inside), {res['mcap_no_meshes_bytes'] / 1e6:.1f} MB "
      f"without, Rerun {res['rrd_bytes'] / 1e6:.1f} MB; the LCM log {res['log_bytes'] / 1e6:.0f} MB")
PY
