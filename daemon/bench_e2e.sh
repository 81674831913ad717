#!/usr/bin/env bash
# Benchmark (make bench): end-to-end latency from a frame's kernel receive time to
# the contact message at an LCM subscriber, with contactd live on vcan buses. It
# needs SocketCAN, so it runs in the CAN environment (host vcan in a private
# network namespace, or the user-mode kernel, whose timing is not the host's).
# Writes DIR/daemon_e2e_host.json and DIR/daemon_e2e.json.
set -u
dir=${1:-build/bench}
cd "$(dirname "$0")/.." || exit 1
mkdir -p "$dir"
out=$(cd "$dir" && pwd)/daemon_e2e.json
# On the host first (no CAN: synthesized frames, C subscriber, private network
# namespace), then in the CAN environment with real vcan buses.
unshare -n sh -c 'ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo &&
  LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0" build/bin/bench_daemon --e2e "$0"' "$dir" || exit 1
PY=build/tools/python3; [ -x "$PY" ] || PY=python3
scripts/can-env.sh "$PY" tests/hil/daemon_hil.py e2e "$out" | grep -v "^  contactd: .* -> " | grep -v "^states:"
test -s "$out"
