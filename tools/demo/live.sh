#!/usr/bin/env bash
# The live half of the demo, run by scripts/demo.sh inside scripts/can-env.sh
# (vcan0..vcan3 up, loopback multicast, LCM_DEFAULT_URL with ttl=0):
#   contactd-logger records every LCM message, contactd runs live at 8 kHz on the
#   vcan buses, contactd-monitor shows what it publishes, contactd-replay puts
#   the scenario's frames on the buses at their recorded 125 us spacing.
# Usage: tools/demo/live.sh SCENARIO_DIR OUT_DIR
set -u
scen=$1 out=$2
mkdir -p "$out"
url=${LCM_DEFAULT_URL:?LCM_DEFAULT_URL must be set by the CAN environment}
pids=()
cleanup() { for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done; }
trap cleanup EXIT
# Stops PID with SIGNAL and waits at most SECONDS for it (a loop that cannot
# keep its rate can starve its own shutdown on a one-CPU machine): 0 if it
# ended by itself, 1 if it had to be killed.
stop_within() {
  local pid=$1 sig=$2 secs=$3 i
  kill -"$sig" "$pid" 2>/dev/null || return 0
  for i in $(seq $((secs * 10))); do
    kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null; return 0; }
    sleep 0.1
  done
  kill -KILL "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
  return 1
}

# In the user-mode kernel every process shares one slow virtual CPU: a SCHED_FIFO
# loop that cannot finish its ticks in time would starve the kernel's own packet
# processing (softirqs), the replayer and the LCM tools, and nothing would move;
# its wake-ups also come with millisecond jitter, so the rig's 375 us sample-age
# limit would call healthy buses stale. There the daemon runs the same
# configuration with settings for that kernel (rt.priority 0, sample ages up to
# 1 s, the most it may be: a loaded host stalls the kernel, replayer and loop for
# hundreds of ms, and the demo is about contacts, not staleness; residuals every 8th tick), and says
# so; on a host with vcan it runs config/rig.yaml as is.
config=config/rig.yaml
if [ "${CONTACTD_CANENV:-}" = uml ]; then
  config=$out/rig-live.yaml
  sed -e "s|^  urdf: rig.urdf|  urdf: $PWD/config/rig.urdf|" -e "s|^dbc: rig.dbc|dbc: $PWD/config/rig.dbc|" \
      -e '/^rt:/,/^[a-z]/s/^  priority: *[0-9]*/  priority: 0/' \
      -e 's/max_age_us: 375/max_age_us: 1000000/' -e 's/residual_decimation: 1 /residual_decimation: 8 /' \
      config/rig.yaml > "$config"
  echo "demo: user-mode kernel: contactd runs with rt.priority 0 (no SCHED_FIFO), sample ages up to 1 s"
  echo "      and residuals every 8th tick, from $config (the host's timing does not hold in that kernel)"
  build/bin/contactd --config "$config" --check > /dev/null 2> "$out/check.err" ||
    { echo "demo: $config is not valid:"; cat "$out/check.err"; exit 1; }
fi

# A scenario with a cell controller's commands (tests/scenarios/commands/NAME.yaml,
# a grasp's set_payload and clear_payload): commands on with a key of this
# run's own, and the Python example supervisor as the cell controller, fed
# the gripper events at their times by tools/demo/cell.py (docs/supervisor.md).
cmds=tests/scenarios/commands/$(basename "$scen").yaml
cell=0
if [ -f "$cmds" ]; then
  cell=1
  key=$PWD/$out/cell.key
  (umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$key")
  # Signed outputs too: the cell controller believes only what contactd signed.
  build/bin/contactd-keygen --force "$out/out.key" >/dev/null
  sed -e "s|^  urdf: rig.urdf|  urdf: $PWD/config/rig.urdf|" -e "s|^dbc: rig.dbc|dbc: $PWD/config/rig.dbc|" \
      -e "s|^  enabled: false|  enabled: true\n  key_file: $key|" \
      -e "s|^  network: false|  network: false\n  sign_key: $out/out.key\n  public_key: $out/out.key.pub|" \
      "$config" > "$out/rig-cell.yaml"
  config=$out/rig-cell.yaml
  echo "demo: $cmds: commands on (a key of this run's own), the example supervisor as the cell controller"
  [ "${CONTACTD_CANENV:-}" = uml ] &&
    echo "      (its gripper events follow the wall clock: the user-mode kernel's replay cannot keep the log's pace,"\
         "so they land at other log times here; tests/hil/daemon_payload.py plays the log in parts instead)"
fi

build/bin/contactd-logger --quiet --force --url "$url" "$out/live.lcm" &
pids+=($!)
logger_pid=$!

build/bin/contactd --config "$config" 2> "$out/contactd.err" &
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
# The replayer stands in for the robot's hubs, which do not wait for the host's
# CPU: it runs above the daemon's SCHED_FIFO priority (rt.priority).
prio=$(sed -n '/^rt:/,/^[a-z]/s/^ *priority: *\([0-9]*\).*/\1/p' config/rig.yaml | head -1)
rprio=$(( ${prio:-80} < 98 ? ${prio:-80} + 10 : 99 ))
[ "$rprio" -gt 99 ] && rprio=99
rt_args=(--rt "$rprio")
# (in the user-mode kernel everything shares the CPU on equal terms)
[ "${CONTACTD_CANENV:-}" = uml ] && { rt_args=(); rprio="none"; }
if [ $cell = 1 ]; then
  rm -f "$out/cell.fifo"; mkfifo "$out/cell.fifo"
  PY=build/tools/python3; [ -x "$PY" ] || PY=python3
  "$PY" tools/examples/supervisor.py --config "$config" --key "$key" --client cell < "$out/cell.fifo" \
    > "$out/cell.out" 2>&1 &
  pids+=($!)
  sup_pid=$!
  "$PY" tools/demo/cell.py "$cmds" > "$out/cell.fifo" 2> "$out/cell.err" &
  pids+=($!)
fi
echo "demo: replaying $scen/can.log onto vcan0..vcan3 (SCHED_FIFO $rprio, time limit ${span} s)"
timeout -s INT -k 5 "$span" build/bin/contactd-replay "$scen/can.log" "${rt_args[@]}" --json "$out/replay-timing.json" 2> "$out/replay.err"
rc=$?
sed 's/^/  /' "$out/replay.err"
if [ $rc -eq 124 ]; then
  echo "demo: contactd-replay could not keep the log's pace here and was stopped after ${span} s"
  rm -f "$out/replay-timing.json"
elif [ $rc -ne 0 ]; then
  echo "demo: contactd-replay failed (exit $rc)"; exit 1
fi
sleep 0.6
if [ $cell = 1 ]; then
  stop_within $sup_pid TERM 5
  echo "demo: the cell controller (tools/examples/supervisor.py) on the gripper events:"
  sed 's/^/  /' "$out/cell.err"
  grep -E '^payload|STOP' "$out/cell.out" | head -20 | sed 's/^/  /'
fi
stop_within $monitor_pid TERM 5
echo "demo: the daemon's state at the end:"
timeout -k 2 10 build/bin/contactd-monitor --config config/rig.yaml --once --timeout 3 | sed 's/^/  /'

rc=0
if ! stop_within $daemon_pid TERM 10; then
  echo "demo: contactd did not stop within 10 s of SIGTERM and was killed"; rc=1
fi
sleep 0.3
stop_within $logger_pid INT 5 || echo "demo: contactd-logger had to be killed"
tail -n 3 "$out/contactd.err" | sed 's/^/  /'
exit $rc
