#!/usr/bin/env bash
# The demo on the reference rig (`make demo` installs, builds, then runs this):
#
#   1. contactd-sim generates the multi-contact scenario (structure + user
#      interface + tool, overlapping) with its ground truth;
#   2. contactd --replay processes its CAN log offline, deterministically;
#   3. live, on real SocketCAN (scripts/can-env.sh: host vcan in a private
#      network, or the user-mode kernel): contactd at 8 kHz on vcan0..vcan3,
#      contactd-monitor's live view, contactd-replay putting the frames on the
#      buses at their 125 us spacing, contactd-logger recording;
#   4. the contacts found, against the truth: segment, link, point error (mm),
#      detection delay (ticks), false positives — offline and live;
#   5. PNG plots under build/demo/.
#
# DEMO_SCENARIO=tests/scenarios/<name>.yaml picks another scenario (one with
# a cell controller's commands, tests/scenarios/commands/<name>.yaml, such as
# the grasp, gets them offline and live); DEMO_LIVE=0 skips the live part.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
out=build/demo
scenario=${DEMO_SCENARIO:-tests/scenarios/multi_contact.yaml}
name=$(basename "$scenario" .yaml)
scen=$out/$name
PY=build/tools/python3
[ -x "$PY" ] || PY=$(command -v python3)

missing=()
for part in "contactd:the daemon" "contactd-sim:the simulator" \
            "contactd-replay:the frame replayer" "contactd-monitor:the live monitor"; do
  [ -x "build/bin/${part%%:*}" ] || missing+=("build/bin/${part%%:*} (${part#*:})")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "demo: cannot run: not built yet:"
  printf '  %s\n' "${missing[@]}"
  echo "demo: run 'make demo' (it builds them)"
  exit 1
fi
step() { printf '\n==== demo %s\n' "$*"; }
mkdir -p "$out"

step "1/5: simulating $scenario"
build/bin/contactd-sim "$scenario" --out "$scen" --no-samples || { echo "demo: contactd-sim failed"; exit 1; }

step "2/5: offline: contactd --replay $scen/can.log (same code path, timed by the log)"
# A scenario's cell controller commands (a grasp's payload), at their log times.
cmds=tests/scenarios/commands/$name.yaml
cmd_args=()
[ -f "$cmds" ] && { cmd_args=(--commands "$cmds"); echo "demo: with the cell controller's commands of $cmds"; }
build/bin/contactd --config config/rig.yaml --replay "$scen/can.log" "${cmd_args[@]}" \
  --output "$out/offline.jsonl" --lcm-log "$out/offline.lcm" || { echo "demo: contactd --replay failed"; exit 1; }

live_ok=0 live_failed=""
if [ "${DEMO_LIVE:-1}" != 0 ]; then
  step "3/5: live: contactd at 8 kHz on vcan0..vcan3, contactd-monitor, contactd-replay"
  rm -f "$out/live.lcm"
  scripts/can-env.sh tools/demo/live.sh "$scen" "$out" ||
    { live_failed="the live part failed (see above)"; echo "demo: $live_failed"; }
  if [ -s "$out/live.lcm" ]; then live_ok=1
  else
    echo "demo: the live run recorded no LCM messages: no live figures"
    live_failed=${live_failed:-"the live run recorded no LCM messages"}
  fi
else
  step "3/5: live part skipped (DEMO_LIVE=0)"
fi

step "4/5: contacts found against the truth"
"$PY" tools/demo/summary.py "$out/offline.lcm" "$scen" --label "offline replay" --json "$out/summary-offline.json"
if [ $live_ok = 1 ] && [ -s "$out/live.lcm" ]; then
  # The live daemon counts ticks from its own start: align both runs on the
  # tick at which each reached RUNNING (good to about a tick).
  offset=$("$PY" - "$out/offline.lcm" "$out/live.lcm" <<'EOF'
import sys
sys.path.insert(0, "tools/demo")
import summary
a, b = summary.running_tick(sys.argv[1]), summary.running_tick(sys.argv[2])
print(0 if a is None or b is None else a - b)
EOF
)
  echo
  "$PY" tools/demo/summary.py "$out/live.lcm" "$scen" --label "live, 8 kHz on vcan" --offset "$offset" \
    --timing "$out/replay-timing.json" --json "$out/summary-live.json"
fi

step "5/5: plots"
"$PY" tools/plots/contactd_plots.py "$out/offline.lcm" --out "$out/plots-offline" --truth "$scen/truth.jsonl"
if [ $live_ok = 1 ] && [ -s "$out/live.lcm" ]; then
  "$PY" tools/plots/contactd_plots.py "$out/live.lcm" --out "$out/plots-live" ||
    echo "demo: no plots from the live run (see above)"
fi
echo
echo "demo: plots: $(ls "$out"/plots-*/*.png 2>/dev/null | tr '\n' ' ')"
if [ $live_ok = 1 ]; then
  echo "demo: summaries: $out/summary-offline.json $out/summary-live.json; LCM logs: $out/offline.lcm $out/live.lcm"
else
  echo "demo: summary: $out/summary-offline.json; LCM log: $out/offline.lcm"
fi
# The robot, its contacts and residuals in a browser, from the log (time
# slider, playback); contactd-export turns the same log into MCAP for Foxglove.
echo "demo: see the contacts on the robot: build/bin/contactd-view $out/offline.lcm --open"
echo "      (then http://127.0.0.1:8077/; --live for a running daemon; Foxglove: build/bin/contactd-export $out/offline.lcm --mcap $out/offline.mcap)"
# A live part that did not work is a failed demo (DEMO_LIVE=0 skips it),
# reported after everything that did work.
if [ -n "$live_failed" ]; then
  echo "demo: FAILED: $live_failed; the offline part above is complete"
  exit 1
fi
echo "demo: done"
