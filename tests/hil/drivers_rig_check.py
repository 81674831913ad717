#!/usr/bin/env python3
"""HIL: rig frames encoded by cantools and sent by can-utils' cansend must come
out of cd_bus + cd_devset with the same physical values.

  drivers_rig_check.py gen N FILE     write N random rig frames: "iface cansend-arg" lines
  drivers_rig_check.py calib FILE     write the calibration matrices of config/rig-protocol.md
  drivers_rig_check.py check FILE OUT compare drivers_hil rig output OUT with FILE; the
                                      wrenches with numpy's product of matrix and gauges
"""
SENSORS = {"BASE_FT": "base_ft", "EE_FT": "ee_ft", "UI_FT": "ui_ft"}
import math
import random
import sys

import cantools
import numpy as np

sys.path.insert(0, "tests/unit/drivers")
from rig_check import md_matrices  # noqa: E402  (the published matrices)

DBC = "config/rig.dbc"
BUS = {0x100: 0, 0x110: 1, 0x120: 2, 0x130: 3}


def gen(n, path):
    db = cantools.database.load_file(DBC)
    rng = random.Random(11)
    seq = {}
    with open(path, "w") as f:
        for i in range(n):
            msg = rng.choice(db.messages)
            raw = {}
            for s in msg.signals:
                lo = math.ceil((s.minimum - s.offset) / s.scale)
                hi = math.floor((s.maximum - s.offset) / s.scale)
                raw[s.name] = rng.randint(lo, hi)
            # counters advance by one per frame of a message, so no gaps are expected
            seqname = [s.name for s in msg.signals if s.name.endswith("_SEQ")][0]
            seq[msg.name] = (seq.get(msg.name, rng.randint(0, 255)) + 1) % 256
            raw[seqname] = seq[msg.name]
            data = msg.encode(raw, scaling=False)
            f.write(f"vcan{BUS[msg.frame_id]} {msg.frame_id:03X}##1{data.hex().upper()}\n")


def calib(path):
    with open(path, "w") as f:
        for name, c in md_matrices("config/rig-protocol.md").items():
            f.write(name + "\n")
            for row in c:
                f.write(" ".join(repr(float(x)) for x in row) + "\n")


def parse_out(path):
    frames = []
    for line in open(path):
        if not line.startswith("frame "):
            continue
        kv = dict(t.split("=", 1) for t in line.split()[1:])
        frames.append(kv)
    return frames


def check(path, out):
    db = cantools.database.load_file(DBC)
    cal = md_matrices("config/rig-protocol.md")
    sent = {b: [] for b in range(4)}
    for line in open(path):
        iface, arg = line.split()
        ident, data = arg.split("##")
        msg = db.get_message_by_frame_id(int(ident, 16))
        vals = msg.decode(bytes.fromhex(data[1:]), decode_choices=False)
        sent[int(iface[4:])].append((msg, vals))
    got = {b: [] for b in range(4)}
    for kv in parse_out(out):
        if kv["used"] == "1":  # the bad frames the test adds are checked by its counters
            got[int(kv["bus"])].append(kv)
    bad = 0
    for b in range(4):
        if len(got[b]) != len(sent[b]):
            print(f"bus {b}: sent {len(sent[b])} frames, drivers_hil saw {len(got[b])}")
            bad += 1
            continue
        for (msg, vals), kv in zip(sent[b], got[b]):
            if int(kv["id"], 16) != msg.frame_id or kv["ts"] != "yes" or kv["used"] != "1":
                print(f"bus {b}: frame {kv} does not match {msg.name} (or has no kernel timestamp)")
                bad += 1
                continue
            for name, v in vals.items():
                if name.endswith("_SEQ") or name.endswith("_STATUS"):
                    continue
                if name not in kv:
                    print(f"bus {b}: {msg.name}.{name} missing from the device output")
                    bad += 1
                    continue
                g = float(kv[name])
                if abs(g - v) > 1e-12 * max(1.0, abs(v)):
                    print(f"bus {b}: {msg.name}.{name}: devices {g!r}, cantools {v!r}")
                    bad += 1
            for pfx, sname in SENSORS.items():
                if f"{pfx}_G0" not in vals:
                    continue
                g = np.array([vals[f"{pfx}_G{k}"] for k in range(6)], dtype=float)
                w = cal[sname] @ g
                for k in range(6):
                    got_w = float(kv[f"{pfx}_W{k}"])
                    if abs(got_w - w[k]) > 1e-9 * max(1.0, np.abs(cal[sname][k] * g).sum()):
                        print(f"bus {b}: {sname} W{k}: devices {got_w!r}, numpy {w[k]!r}")
                        bad += 1
            if any(k.endswith("_STALE") for k in kv):
                print(f"bus {b}: a joint value was stale or not from this frame: {kv}")
                bad += 1
    n = sum(len(v) for v in sent.values())
    if bad:
        print(f"FAIL: {bad} difference(s)")
        return 1
    print(f"ok: {n} cansend frames on 4 buses decoded by cd_bus + cd_devset to cantools' physical values;"
          " wrenches equal numpy's calibration products")
    return 0


if __name__ == "__main__":
    if sys.argv[1] == "gen":
        gen(int(sys.argv[2]), sys.argv[3])
    elif sys.argv[1] == "calib":
        calib(sys.argv[2])
    else:
        sys.exit(check(sys.argv[2], sys.argv[3]))
