#!/usr/bin/env python3
"""Independent check of the simulator's CAN log: decodes it with cantools (not
contactd's codec) and the rig configuration's signal layout, converts gauges
to wrenches with the configured calibration, and compares every frame with
the samples the simulator meant to send (samples.jsonl), within each field's
quantization.

    check_can.py RIG.yaml CAN.log SAMPLES.jsonl    exit 0 when all agree
"""
import json
import os
import sys

import cantools
import numpy as np
import yaml


def main():
    rig_path, log_path, samples_path = sys.argv[1:4]
    rig = yaml.safe_load(open(rig_path))
    db = cantools.database.load_file(os.path.join(os.path.dirname(rig_path), rig["dbc"]))
    iface_of = {m: b["iface"] for b in rig["buses"] for m in b["messages"]}
    joints = rig["model"]["joints"]
    sensors = [s["name"] for s in rig["model"]["sensors"]]

    def ref(s):
        m, g = s.split(".")
        return m, g

    samples = [json.loads(l) for l in open(samples_path)]
    frames = {}  # (tick, message) -> (iface, signals)
    counters = set()
    for j in rig["devices"]["joints"]:
        if "counter" in j:
            counters.add(ref(j["counter"]))
    for f in rig["devices"]["ft"]:
        for c in f.get("counters", []):
            counters.add(ref(c))
    n_lines = 0
    t0 = None
    for line in open(log_path):
        p = line.split()
        if not p:
            continue
        n_lines += 1
        t = float(p[0].strip("()"))
        iface, fr = p[1], p[2]
        if "##" in fr:
            ident, rest = fr.split("##")
            data = bytes.fromhex(rest[1:])
        else:
            ident, rest = fr.split("#")
            data = bytes.fromhex(rest)
        msg = db.get_message_by_frame_id(int(ident, 16))
        sig = msg.decode(data, decode_choices=False, scaling=True)
        if t0 is None:
            t0 = t
        k = round((t - t0) * 8000)
        if iface != iface_of[msg.name]:
            sys.exit(f"{log_path}:{n_lines}: {msg.name} on {iface}, configured on {iface_of[msg.name]}")
        frames[(k, msg.name)] = sig
    worst = {"q": 0.0, "qd": 0.0, "tau": 0.0, "f": 0.0, "m": 0.0}
    bad = 0
    for s in samples:
        k = s["k"]
        for (m, c) in counters:
            if frames[(k, m)][c] != k % 256:
                sys.exit(f"tick {k}: counter {m}.{c} = {frames[(k, m)][c]}, expected {k % 256}")
        for j in rig["devices"]["joints"]:
            d = joints.index(j["name"])
            for key, field, res in (("position", "q", 1e-7), ("velocity", "qd", 1e-6), ("torque", "tau", 1e-4)):
                m, g = ref(j[key])
                e = abs(frames[(k, m)][g] - s[field][d])
                worst[field] = max(worst[field], e / res)
                if e > 0.5 * res * (1 + 1e-6) + 1e-12:
                    bad += 1
                    if bad < 5:
                        print(f"tick {k}: {j['name']} {field}: CAN {frames[(k, m)][g]} vs sample {s[field][d]}")
        for f in rig["devices"]["ft"]:
            C = np.array(f["calibration"], dtype=float)
            g = np.array([frames[(k,) + (ref(x)[0],)][ref(x)[1]] for x in f["gauges"]], dtype=float)
            w = C @ (g - np.array(f.get("zero", [0] * 6))) - np.array(f.get("bias", [0] * 6))
            want = np.array(s["ft"][f["name"]])
            tol = 0.5 * np.abs(C).sum(axis=1) * (1 + 1e-6) + 1e-12  # half a count on every gauge
            err = np.abs(w - want)
            worst["f"] = max(worst["f"], float(np.max(err[:3] / tol[:3])))
            worst["m"] = max(worst["m"], float(np.max(err[3:] / tol[3:])))
            if np.any(err > tol):
                bad += 1
                if bad < 5:
                    print(f"tick {k}: {f['name']}: CAN wrench {w} vs sample {want}")
    print(f"check_can: {n_lines} frames, {len(samples)} ticks decoded by cantools; worst error in units of "
          f"the allowed quantization: " + ", ".join(f"{k} {v:.3f}" for k, v in worst.items()))
    if len(frames) != len(samples) * len(iface_of):
        sys.exit(f"{len(frames)} frames for {len(samples)} ticks and {len(iface_of)} messages")
    if bad:
        sys.exit(f"{bad} mismatches")


if __name__ == "__main__":
    main()
