#!/usr/bin/env bash
# The live half of the demo, run by scripts/demo.sh inside scripts/can-env.sh
# (vcan0..vcan3 up, loopback multicast, LCM_DEFAULT_URL with ttl=0):
#   lcm-logger records every LCM message, contactd runs live at 8 kHz on the
#   vcan buses, contactd-monitor shows what it publishes, contactd-replay puts
#   the scenario's frames on the buses at their recorded 125 us spacing.
# Usage: tools/demo/live.sh SCENARIO_DIR OUT_DIR
set -u
scen=$1 out=$2
mkdir -p "$out"
url=${LCM_DEFAULT_URL:?LCM_DEFAULT_URL must be set by the CAN environment}
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; }
trap cleanup EXIT

lcm-logger -q -f --lcm-url="$url" "$out/live.lcm" &
pids+=($!)
logger_pid=$!

build/bin/contactd --config config/rig.yaml 2> "$out/contactd.err" &
pids+=($!)
daemon_pid=$!
for _ in $(seq 100); do
  grep -q "publishing on" "$out/contactd.err" 2>/dev/null && break
  kill -0 $daemon_pid 2>/dev/null || break
  sleep 0.05
done
if ! grep -q "publishing on" "$out/contactd.err"; then
  echo "demo: contactd did not start:"; cat "$out/contactd.err"; exit 1
fi
sed 's/^/  /' "$out/contactd.err"

# The live view; its blocks go to this stream every 0.5 s.
build/bin/contactd-monitor --config config/rig.yaml --interval 0.5 &
pids+=($!)
monitor_pid=$!
sleep 0.3

# The log's duration sets a time limit: a machine that cannot keep the pace
# (the replayer starved by an overrunning loop) is stopped and reported, not waited for.
span=$(awk 'NR==1{gsub(/[()]/,"",$1); a=$1} END{gsub(/[()]/,"",$1); printf "%d", ($1-a)*3+10}' "$scen/can.log")
rm -f "$out/replay-timing.json"
echo "demo: replaying $scen/can.log onto vcan0..vcan3 (time limit ${span} s)"
timeout -s INT "$span" build/bin/contactd-replay "$scen/can.log" --rt 70 --json "$out/replay-timing.json" 2> "$out/replay.err"
rc=$?
sed 's/^/  /' "$out/replay.err"
if [ $rc -eq 124 ]; then
  echo "demo: contactd-replay could not keep the log's pace here and was stopped after ${span} s"
  rm -f "$out/replay-timing.json"
elif [ $rc -ne 0 ]; then
  echo "demo: contactd-replay failed (exit $rc)"; exit 1
fi
sleep 0.6
kill $monitor_pid 2>/dev/null; wait $monitor_pid 2>/dev/null
echo "demo: the daemon's state at the end:"
build/bin/contactd-monitor --config config/rig.yaml --once --timeout 3 | sed 's/^/  /'

kill -TERM $daemon_pid
wait $daemon_pid
drc=$?
sleep 0.3
kill -INT $logger_pid 2>/dev/null; wait $logger_pid 2>/dev/null
tail -n 3 "$out/contactd.err" | sed 's/^/  /'
[ $drc -eq 0 ] || { echo "demo: contactd exited with status $drc"; exit 1; }
exit 0
