#!/usr/bin/env python3
"""Loads every robot description example-robot-data publishes, unmodified,
with contactd-model, and says for each whether it loads and why not.

The configuration written for each is the plainest one: every movable joint
actuated, in URDF order, no sensor (contactd has no joint limit). Refusals
are counted by reason: the message's kind, with the names and numbers of
the one description taken out.

usage: load_all.py CONTACTD_MODEL [--json OUT]    (prints a table; exit 0)
"""
import argparse
import collections
import re
import json
import os
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET



def reason(msg):
    """The kind of a refusal: the message without its file, line, quoted
    names and numbers."""
    m = re.sub(r"^\S+:\d+:\s*", "", msg)
    m = re.sub(r"'[^']*'", "'…'", m)
    m = re.sub(r"\"[^\"]*\"", "\"…\"", m)
    m = re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "#", m)
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tool")
    ap.add_argument("--json")
    a = ap.parse_args()
    prefix = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
    root = os.path.join(prefix, "share", "example-robot-data", "robots")
    if not os.path.isdir(root):
        print("load_all: example-robot-data is not installed (scripts/install-deps.sh)")
        sys.exit(2)
    env = dict(os.environ, AMENT_PREFIX_PATH=prefix)
    urdfs = sorted(os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs if f.endswith(".urdf"))
    rows, tally, reasons = [], collections.Counter(), collections.Counter()
    tmp = tempfile.mkdtemp(prefix="cd_load_all.")
    for u in urdfs:
        name = os.path.relpath(u, root)
        try:
            r = ET.parse(u).getroot()
            movable = [j.get("name") for j in r.findall("joint")
                       if j.get("type") in ("revolute", "continuous", "prismatic")]
        except ET.ParseError as e:
            movable = []
        actuated = movable
        cfg = os.path.join(tmp, "c.yaml")
        with open(cfg, "w") as f:
            f.write("model:\n  urdf: %s\n  joints: %s\n" % (json.dumps(u), json.dumps(actuated)))
        p = subprocess.run([a.tool, "info", "--config", cfg], capture_output=True, text=True, env=env)
        if p.returncode == 0:
            d = json.loads(p.stdout)
            status = "loads"
            why = "%d joints, %d links, %d shapes, %d warnings" % (len(actuated), len(d["links"]),
                                                                   d["collision_shapes"], len(d["warnings"]))
            tally["loads"] += 1
        else:
            status = "refused"
            why = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "exit %d" % p.returncode
            why = why.replace(tmp + "/", "").replace(root + "/", "")
            tally["refused"] += 1
            reasons[reason(why)] += 1
        rows.append({"urdf": name, "status": status, "detail": why})
        print("%-60s %-36s %s" % (name, status, why))
    print("%d descriptions: %s" % (len(urdfs), ", ".join("%s %d" % kv for kv in sorted(tally.items()))))
    for r, k in reasons.most_common():
        print("  refused %2d: %s" % (k, r))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"total": len(urdfs), "tally": tally, "refusals": reasons, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
