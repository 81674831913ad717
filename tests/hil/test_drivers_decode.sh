#!/usr/bin/env bash
# Frames encoded independently (cantools) and sent by can-utils' cansend on the
# rig's four buses are received by cd_bus (FD, exact-id filters, kernel
# timestamps) and decoded by cd_devset to the same physical values, the F/T
# wrenches (rig calibration matrices) to numpy's matrix products; bad frames
# (wrong length, classic frame for an FD id) are counted, not decoded.
set -euo pipefail
w=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$w"' EXIT
# The Python that has cantools: $PYTHON, python3, or the host's pyenv one
# (inside the user-mode kernel PATH holds only the system directories).
PY=
for c in ${PYTHON:-} python3 /root/.pyenv/versions/*/bin/python3; do
  if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import cantools' 2>/dev/null; then PY=$c; break; fi
done
[ -n "$PY" ] || { echo "no Python with cantools (scripts/install-deps.sh installs it)"; exit 1; }
n=80
$PY tests/hil/drivers_rig_check.py gen $n "$w/frames"
$PY tests/hil/drivers_rig_check.py calib "$w/calib"
build/bin/hil/drivers_hil rig --calib "$w/calib" --n $((n + 3)) --ms 30000 > "$w/out" 2> "$w/err" &
pid=$!
for _ in $(seq 100); do grep -q ready "$w/err" 2>/dev/null && break; sleep 0.05; done
grep -q ready "$w/err" || { cat "$w/err"; echo "drivers_hil did not start"; exit 1; }
while read -r iface frame; do cansend "$iface" "$frame"; done < "$w/frames"
cansend vcan0 '100##1'$(printf '00%.0s' $(seq 16))   # 16 bytes: wrong length
cansend vcan1 110#1122                                # classic frame for an FD message
cansend vcan2 '7FF##1'$(printf '00%.0s' $(seq 32))   # not in the filter: never delivered
cansend vcan3 '130##1'$(printf '00%.0s' $(seq 48))   # 48 bytes: wrong length
wait $pid
grep -q "devset frames=$((n + 3)) used=$n bad_len=2 bad_kind=1 unknown=0" "$w/out" || {
  grep -v '^frame' "$w/out"; echo "bad frames were not counted as expected"; exit 1; }
if grep '^joint' "$w/out" | grep -qv 'gaps=0 repeats=0'; then
  grep '^joint' "$w/out"; echo "sequence gaps where none were sent"; exit 1
fi
$PY tests/hil/drivers_rig_check.py check "$w/frames" "$w/out"
