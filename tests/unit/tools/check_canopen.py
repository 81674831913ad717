#!/usr/bin/env python3
"""contactd-canopen's generate, checked without CAN (tests/unit/tools/test_canopen.sh)."""
import os
import shutil
import struct
import subprocess
import sys
import tempfile

import cantools

TOOL = [sys.executable, "tools/canopen/contactd_canopen.py"]
FAILS = []
PASSED = [0]


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if cond:
        PASSED[0] += 1
    else:
        FAILS.append(what)


def run(args, **kw):
    return subprocess.run(TOOL + args, capture_output=True, text=True, **kw)


tmp = tempfile.mkdtemp(prefix="cdd-canopen-")
try:
    # 1. What is shipped is what the tool makes of its mapping today.
    for mapping, dbc, frag in (("config/profiles/cia402/cia402_mapping.yaml", "config/profiles/cia402/cia402.dbc",
                                "config/profiles/cia402/cia402.yaml"),
                               ("config/rig_cots/drives_can0.canopen.yaml", "config/rig_cots/drives_can0.dbc",
                                "config/rig_cots/drives_can0.yaml"),
                               ("config/rig_cots/drives_can1.canopen.yaml", "config/rig_cots/drives_can1.dbc",
                                "config/rig_cots/drives_can1.yaml")):
        d, y = os.path.join(tmp, "g.dbc"), os.path.join(tmp, "g.yaml")
        r = run(["generate", mapping, "--dbc", d, "--yaml", y])
        check(r.returncode == 0, f"generate {mapping} ({r.stderr.strip()})")
        same = open(d, "rb").read() == open(dbc, "rb").read()
        # The fragment names its DBC relative to itself: compare all but that line.
        fy = [l for l in open(y).read().splitlines() if not l.startswith("dbc:")]
        fs = [l for l in open(frag).read().splitlines() if not l.startswith("dbc:")]
        check(same and fy == fs, f"{dbc} and {frag} are up to date with {mapping} (`make profiles`)")

    # 2. cantools reads a TPDO1 of node 1 as CiA 402 says: position actual
    # value in increments (524288 per motor turn, gear 100), vl velocity in
    # motor rpm, torque in per mille of the rated torque (0x6076 = 310 mN m
    # in the EDS) -- at the joint.
    db = cantools.database.load_file("config/profiles/cia402/cia402.dbc")
    m = db.get_message_by_frame_id(0x181)
    raw = struct.pack("<ihh", 524288 * 100 * 3 // 4, -1500, 250)
    v = m.decode(raw)
    check(abs(v["N1_POSITION_ACTUAL_VALUE"] - 0.75) < 1e-12 and m.get_signal_by_name("N1_POSITION_ACTUAL_VALUE").unit == "rev",
          f"position: 3/4 of a joint turn in increments reads 0.75 rev (got {v['N1_POSITION_ACTUAL_VALUE']})")
    check(abs(v["N1_VL_VELOCITY_ACTUAL_VALUE"] + 15.0) < 1e-12,
          f"velocity: -1500 motor rpm behind a 100:1 gear reads -15 rpm (got {v['N1_VL_VELOCITY_ACTUAL_VALUE']})")
    check(abs(v["N1_TORQUE_ACTUAL_VALUE"] - 250 * 0.310 / 1000 * 100) < 1e-12,
          f"torque: 250 per mille of 0.31 N m, times 100, reads 7.75 N m (got {v['N1_TORQUE_ACTUAL_VALUE']})")
    check(db.get_message_by_frame_id(0x281).length == 2, "TPDO2 carries the 16-bit statusword")

    # 3. The daemon takes the fragment: rig_cots uses the drives' as they are.
    r = subprocess.run(["build/bin/contactd", "--config", "config/rig_cots.yaml", "--check"], capture_output=True, text=True)
    check(r.returncode == 0 and "configuration valid (7 joints, 2 sensors, 2 buses, 1000 Hz)" in r.stderr,
          "contactd --check takes rig_cots with the drives' generated DBCs")

    # 4. Bad mappings, refused with the file and the node.
    base = open("config/profiles/cia402/cia402_mapping.yaml").read()
    cases = [("objects: [0x6064, 0x6044, 0x6077]", "objects: [0x6064, 0x6044, 0x2ABC]",
              "nodes[0].tpdo[0]: object 0x2ABC is not in the EDS"),
             ("objects: [0x6064, 0x6044, 0x6077]", "objects: [0x6064, 0x606C, 0x6064, 0x6064]",
              "nodes[0].tpdo[0]: its objects take 128 bits, a PDO at most 64"),
             ("{pdo: 1, transmission: sync", "{pdo: 5, transmission: sync", "nodes[0].tpdo[0].pdo: expected 1..4"),
             ("torque: {object: 0x6077, gear: 100}", "torque: {object: 0x6078, gear: 100}",
              "nodes[0].torque: object 0x6078 is in no TPDO of the node")]
    for a, b, want in cases:
        p = os.path.join(tmp, "m.yaml")
        with open(p, "w") as f:
            f.write(base.replace(a, b))
        shutil.copy("config/profiles/cia402/e35.eds", tmp)
        r = run(["generate", p, "--dbc", os.path.join(tmp, "x.dbc"), "--yaml", os.path.join(tmp, "x.yaml")])
        check(r.returncode == 1 and want in r.stderr and p in r.stderr, f"refused: {want} ({r.stderr.strip()})")
finally:
    shutil.rmtree(tmp)
print(f"canopen: {PASSED[0]} passed, {len(FAILS)} failed")
sys.exit(1 if FAILS else 0)
