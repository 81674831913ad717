#!/usr/bin/env python3
"""Consistency of the reference rig's CAN side (run from the repo root):
  - config/rig.dbc, read by cantools: four 32-byte CAN FD messages, one per
    bus, ids as in config/rig-protocol.md;
  - the calibration matrices published in config/rig-protocol.md are the ones
    config/rig.yaml gives the daemon (exactly), and are well conditioned;
  - every MESSAGE.SIGNAL that config/rig.yaml names exists in the DBC.
Exits non-zero on any inconsistency."""
import re
import sys

import cantools
import numpy as np


def md_matrices(path):
    text = open(path).read()
    out = {}
    for name, block in re.findall(r"### (\w+)\s+```yaml\s+calibration:[^\n]*\n(.*?)```", text, re.S):
        rows = [[float(x) for x in r.strip().lstrip("- ").strip("[]").split(",")]
                for r in block.strip().splitlines()]
        out[name] = np.array(rows)
    return out


def yaml_calibrations(text):
    """name -> 6x6 matrix for every "name: X ... calibration:" followed by six
    "- [..]" rows (the daemon's YAML layout; plain text, so no YAML module)."""
    out = {}
    for m in re.finditer(r"name:\s*(\w+)(?:(?!name:).)*?calibration:\s*\n((?:\s*-\s*\[[^\]]*\]\s*\n){6})",
                         text, re.S):
        rows = re.findall(r"\[([^\]]*)\]", m.group(2))
        out[m.group(1)] = np.array([[float(x) for x in r.split(",")] for r in rows])
    return out


def main():
    bad = []
    db = cantools.database.load_file("config/rig.dbc", strict=True)
    ids = sorted(m.frame_id for m in db.messages)
    if ids != [0x100, 0x110, 0x120, 0x130]:
        bad.append(f"rig.dbc ids {[hex(i) for i in ids]}")
    for m in db.messages:
        if not m.is_fd or m.length != 32 or m.is_extended_frame:
            bad.append(f"{m.name}: fd={m.is_fd} len={m.length} ext={m.is_extended_frame}")
    md = md_matrices("config/rig-protocol.md")
    if sorted(md) != ["base_ft", "ee_ft", "ui_ft"]:
        bad.append(f"rig-protocol.md matrices: {sorted(md)}")
    for n, c in md.items():
        if c.shape != (6, 6) or not np.isfinite(c).all() or np.linalg.cond(c) > 1e3:
            bad.append(f"{n}: calibration shape {c.shape}, condition {np.linalg.cond(c):.3g}")
    ytext = open("config/rig.yaml").read()
    ycal = yaml_calibrations(ytext)
    for n, c in md.items():
        if n not in ycal:
            bad.append(f"rig.yaml has no calibration for {n}")
        elif ycal[n].shape != c.shape or not (ycal[n] == c).all():
            bad.append(f"rig.yaml calibration of {n} differs from rig-protocol.md")
    sigs = {(m.name, s.name) for m in db.messages for s in m.signals}
    body = "\n".join(l.split("#", 1)[0] for l in ytext.splitlines())  # without comments
    refs = re.findall(r"\b([A-Z][A-Z0-9_]*\.[A-Z][A-Z0-9_]*)\b", body)
    for r in refs:
        if tuple(r.split(".")) not in sigs:
            bad.append(f"rig.yaml names {r}, not in rig.dbc")
    if not refs:
        bad.append("rig.yaml names no MESSAGE.SIGNAL at all")
    for b in bad:
        print("rig check:", b)
    if bad:
        return 1
    print(f"rig check: DBC layout, {len(md)} calibration matrices and {len(refs)} signal references consistent")
    return 0


if __name__ == "__main__":
    sys.exit(main())
