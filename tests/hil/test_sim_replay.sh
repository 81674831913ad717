#!/usr/bin/env bash
# contactd-replay in the vcan bed.
#  A. A simulated scenario's candump log (4 CAN FD buses, one frame per bus
#     every 125 us) is played onto vcan0..vcan3: candump, an independent
#     receiver, must see every frame, byte-identical and in order per bus, and
#     the replayer must account for all of them as sent. Its timing figures
#     are printed (not asserted: timing belongs to benchmarks).
#  B. While it replays, vcan1 is taken down and brought back: the replayer
#     must survive, count what it could not send on vcan1 (and nothing on the
#     other buses), reopen the bus, and its "sent" count must equal what
#     candump received on each bus.
set -euo pipefail
bin=build/bin
mkdir -p build/hil
w=$(mktemp -d build/hil/sim_replay.XXXXXX)
cdpid=
cleanup() { [ -n "$cdpid" ] && kill "$cdpid" 2>/dev/null; ip link set vcan1 up 2>/dev/null || true; }
trap cleanup EXIT

# The user-mode kernel makes every system call slow (a few hundred us per
# send), so there the log is played slower; on a host with vcan at speed 1.
if [ "${CONTACTD_CANENV:-}" = uml ]; then speed=0.05 dur=0.1; else speed=1 dur=0.5; fi
echo "bed: ${CONTACTD_CANENV:-?}, speed $speed, ${dur} s of log"
$bin/contactd-sim tests/scenarios/free_motion.yaml --duration $dur --out "$w/gen" --no-samples
log="$w/gen/can.log"

start_candump() {
  cdlog=$1
  candump -L -D -d -r 8388608 any > "$1" 2> "$1.err" &
  cdpid=$!
  sleep 0.5   # candump has no ready signal
}
# candump may still be draining its socket when the replayer ends (the
# user-mode kernel on a loaded host lags by seconds): stop it once its output
# has not grown for a second, not after a fixed pause.
stop_candump() {
  local prev=-1 cur i
  for i in $(seq 60); do
    cur=$(stat -c %s "$cdlog" 2>/dev/null || echo 0)
    [ "$cur" = "$prev" ] && break
    prev=$cur; sleep 0.5
  done
  kill "$cdpid" 2>/dev/null || true
  wait "$cdpid" 2>/dev/null || true
  cdpid=
}

echo "== A: complete replay"
start_candump "$w/rx_a.log"
$bin/contactd-replay "$log" --speed $speed --json "$w/a.json"
stop_candump
python3 - "$log" "$w/rx_a.log" "$w/a.json" <<'PY'
import json, sys
from collections import defaultdict
log, rx, js = sys.argv[1:4]
def norm(fr):
    # Kernels since 5.14 mark received FD frames with CANFD_FDF (0x4) in the
    # flags nibble after '##'; only BRS (1) and ESI (2) are the sender's.
    if "##" in fr:
        i, rest = fr.split("##", 1)
        return f"{i}##{int(rest[0], 16) & 3:X}{rest[1:]}"
    return fr
def frames(path):
    per = defaultdict(list)
    for line in open(path):
        p = line.split()
        if len(p) >= 3 and p[0].startswith("("):
            per[p[1]].append(norm(p[2]))
    return per
sent, got = frames(log), frames(rx)
if any("DROPCOUNT" in l or "dropped" in l for l in open(rx)):
    sys.exit("candump itself dropped frames: the receiver, not the replayer, is too slow here")
st = json.load(open(js))
total = sum(len(v) for v in sent.values())
print(f"log: {total} frames on {sorted(sent)}; replayer: sent {st['sent']}, unsent {st['unsent']}, "
      f"wake-ups {st['wakeups']}, late mean {st['late_mean_us']:.1f} us p99 {st['late_p99_us']:.1f} us "
      f"max {st['late_max_us']:.1f} us")
assert st["frames"] == total and st["sent"] == total and st["unsent"] == 0, st
ticks = total // len(sent)
assert st["wakeups"] == ticks, f"{st['wakeups']} wake-ups for {ticks} distinct timestamps"
for ifc, fr in sent.items():
    assert got.get(ifc) == fr, f"{ifc}: candump saw {len(got.get(ifc, []))} frames, log has {len(fr)}" \
        + ("" if len(got.get(ifc, [])) != len(fr) else " (different content or order)")
# Achieved spacing at the receiver (kernel timestamps), for information.
ts = [float(l.split()[0].strip("()")) for l in open(rx) if l.startswith("(") and " vcan0 " in l]
gaps = sorted(b - a for a, b in zip(ts, ts[1:]))
print(f"vcan0 receive gaps: median {gaps[len(gaps)//2]*1e6:.1f} us, p99 {gaps[int(len(gaps)*0.99)]*1e6:.1f} us "
      f"(log spacing 125 us / speed {st['speed']})")
print("A ok: every frame received, identical and in order on each bus")
PY

echo "== B: a bus goes down during the replay"
start_candump "$w/rx_b.log"
set +e
$bin/contactd-replay "$log" --speed $speed --loops 4 --json "$w/b.json" &
rpid=$!
# Down for the second of the four passes (a pass lasts dur/speed seconds).
pass=$(awk -v d=$dur -v s=$speed 'BEGIN{print d/s}')
sleep "$(awk -v p=$pass 'BEGIN{print 1.2*p}')"; ip link set vcan1 down
sleep "$(awk -v p=$pass 'BEGIN{print 0.6*p}')"; ip link set vcan1 up
wait $rpid
rc=$?
set -e
stop_candump
echo "replayer exit status $rc (3 = some frames unsent)"
[ $rc -eq 3 ] || { echo "expected exit status 3"; cat "$w/b.json"; exit 1; }
python3 - "$w/rx_b.log" "$w/b.json" <<'PY'
import json, sys
from collections import Counter
rx, js = sys.argv[1:3]
st = json.load(open(js))
got = Counter(l.split()[1] for l in open(rx) if l.startswith("("))
print("replayer:", json.dumps(st["buses"]))
print("candump :", dict(sorted(got.items())))
assert st["sent"] + st["unsent"] == st["frames"], st
for b in st["buses"]:
    assert b["sent"] + b["unsent"] == b["frames"], b
    assert got[b["iface"]] == b["sent"], f"{b['iface']}: candump {got[b['iface']]} vs sent {b['sent']}"
    if b["iface"] == "vcan1":
        assert b["unsent"] > 0, "vcan1 was down but nothing counted unsent"
        assert b["sent"] > b["frames"] // 4, "vcan1 never came back (no frames after the outage)"
    else:
        assert b["unsent"] == 0, f"{b['iface']} lost frames though it stayed up"
print(f"B ok: {st['unsent']} frames counted unsent on vcan1, every sent frame received, other buses complete")
PY
rm -rf "$w"
