#!/usr/bin/env python3
"""contactd --check on the profiles' configurations (tests/unit/daemon/test_profiles.sh)."""
import os
import re
import shutil
import subprocess
import sys
import tempfile

FAILS, PASSED = [], [0]


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if cond:
        PASSED[0] += 1
    else:
        FAILS.append(what)


def run(config):
    r = subprocess.run(["build/bin/contactd", "--config", config, "--check"], capture_output=True, text=True)
    return r.returncode, r.stderr


# rig_cots: the ATI's poll, the RFT's start, each drive's NMT start and the SYNC.
rc, out = run("config/rig_cots.yaml")
check(rc == 0 and "configuration valid (7 joints, 2 sensors, 2 buses, 1000 Hz)" in out, "rig_cots is valid")
want = [r"bus can0 \(vcan0\) sends:", r"ati_poll +id 0x7F0 +\[\] +every 2 ticks \(500 Hz\)",
        r"bus can1 \(vcan1\) sends:",
        r"rft_start +id 0x064 +\[0B 00 00 00 00 00 00 00\] +at start, after the bus reopens, when ee_ft falls "
        r"silent and every 100 ms while it is"]
for n in range(1, 8):
    want.append(r"nmt_start_%d +id 0x000 +\[01 %02X\] +at start, after the bus reopens, at a boot-up of panda_joint%d, "
                r"when panda_joint%d falls silent and every 100 ms while it is .*canopen NMT master" % (n, n, n, n))
want.append(r"sync +id 0x080 +\[\] +every tick \(1000 Hz\) .*canopen SYNC producer")
for w in want:
    check(re.search(w, out) is not None, "rig_cots --check lists: %s" % w)
loads = dict(re.findall(r"bus (can\d): load ([0-9.]+) %", out))
check(loads == {"can0": "78.1", "can1": "75.6"}, "rig_cots bus loads, what contactd sends included (%s)" % loads)

# The ODrive profile's rig: the axes need nothing; only the ATI's poll.
rc, out = run("config/profiles/odrive/rig_odrive.yaml")
check(rc == 0 and "configuration valid (7 joints, 1 sensors, 4 buses, 1000 Hz)" in out, "rig_odrive is valid")
check(re.search(r"bus can0 \(vcan0\) sends:\n  ati_poll", out) is not None, "rig_odrive lists the ATI's poll")
for b in (1, 2, 3):
    check("bus can%d (vcan%d) sends nothing" % (b, b) in out, "rig_odrive: can%d sends nothing" % b)

tmp = tempfile.mkdtemp(prefix="cdd-profiles-")
try:
    src = open("config/profiles/odrive/rig_odrive.yaml").read()
    for f in ("odrive-cansimple-0.6.10.dbc",):
        shutil.copy("config/profiles/odrive/" + f, tmp)
    os.makedirs(os.path.join(tmp, "x"))
    shutil.copy("config/profiles/ati_ft_can/ati_ft_can.dbc", tmp)
    base = src.replace("urdf: ../../rig.urdf", "urdf: " + os.path.abspath("config/rig.urdf")) \
              .replace("../ati_ft_can/ati_ft_can.dbc", "ati_ft_can.dbc")

    def refused(a, b, want):
        p = os.path.join(tmp, "c.yaml")
        open(p, "w").write(base.replace(a, b, 1))
        rc, out = run(p)
        check(rc == 1 and want in out, "refused: %s (%s)" % (want, out.strip().splitlines()[-1] if out.strip() else ""))

    # ODrive's temperature is "deg C": no angle. The line is the DBC's.
    line = next(i + 1 for i, l in enumerate(open(os.path.join(tmp, "odrive-cansimple-0.6.10.dbc"), newline=""))
                if "SG_ FET_Temperature" in l)
    refused("position: Axis0_Get_Encoder_Estimates.Pos_Estimate", "position: Axis0_Get_Temperature.FET_Temperature",
            "devices: panda_joint1: pos: %s/odrive-cansimple-0.6.10.dbc:%d: signal 'FET_Temperature' of message "
            "'Axis0_Get_Temperature' has unit 'deg C', which is not an angle contactd converts" % (tmp, line))
    refused("{name: ati_poll, id: 0x7F0, data: [], every_ticks: 2}",
            "{name: ati_poll, id: 0x7F0, data: [], every_ticks: 2}\n      - {name: go, id: 0x00C, data: [0, 0, 0, 0, 0, 0, 0, 0], when: [start]}",
            "got id 0xC = message 'Axis0_Set_Input_Pos' of")
    refused("dbc: [odrive-cansimple-0.6.10.dbc, ati_ft_can.dbc]",
            "dbc: [odrive-cansimple-0.6.10.dbc, ati_ft_can.dbc, odrive-cansimple-0.6.10.dbc]",
            "odrive-cansimple-0.6.10.dbc:39: message 'Axis0_Get_Version' (id 0x0): already in")
finally:
    shutil.rmtree(tmp)
print("profiles: %d passed, %d failed" % (PASSED[0], len(FAILS)))
sys.exit(1 if FAILS else 0)
