#!/usr/bin/env python3
"""The wrong-bus check of tests/unit/daemon/test_wrong_bus.c, on a scenario
in DIR (contactd-sim's can.log): the log as it is (the negative control) and
with a copy of every WRIST_HUB frame on can3's interface, both replayed by
contactd; the DBC names WRIST_HUB's id (cantools, an independent reader).

  check_wrong_bus.py DIR"""
import json
import os
import subprocess
import sys

import cantools

d = sys.argv[1]
fails = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        fails.append(what)


wrist = cantools.database.load_file("config/rig.dbc").get_message_by_name("WRIST_HUB").frame_id
src = os.path.join(d, "can.log")
bad = os.path.join(d, "wrong.log")
copied = 0
with open(src) as f, open(bad, "w") as g:
    for line in f:
        g.write(line)
        # "(t) iface id##flags data": a WRIST_HUB frame also appears on vcan3.
        t, iface, frame = line.split()
        ident = frame.split("#")[0]
        if int(ident, 16) == wrist:
            g.write("%s vcan3 %s\n" % (t, frame))
            copied += 1
check(copied > 1000, "%d WRIST_HUB frames copied onto can3's interface" % copied)


def replay(log, tag):
    out = os.path.join(d, tag + ".jsonl")
    r = subprocess.run(["build/bin/contactd", "--quiet", "--config", "config/rig.yaml", "--replay", log,
                        "--output", out, "--streams", "status,events"], capture_output=True, text=True)
    check(r.returncode == 0, "%s: contactd --replay exits 0 (%s)" % (tag, r.stderr.strip()[-200:]))
    recs = [json.loads(x) for x in open(out)] if os.path.exists(out) else []
    status = [x for x in recs if x.get("type") == "status"]
    onsets = sorted(x.get("segment") for x in recs if x.get("type") == "event" and x.get("kind") == "onset")
    last = status[-1] if status else {}
    buses = {b["name"]: b for b in last.get("buses", [])}
    return buses, onsets


ok_buses, ok_onsets = replay(src, "clean")
bad_buses, bad_onsets = replay(bad, "wrong")
check(all(b.get("wrong_bus") == 0 for b in ok_buses.values()) and ok_buses,
      "negative control: nothing on a wrong bus in the log as it is (%s)" %
      {k: v.get("wrong_bus") for k, v in ok_buses.items()})
check(bad_buses.get("can3", {}).get("wrong_bus") == copied,
      "every copied frame refused on can3: %s of %d" % (bad_buses.get("can3", {}).get("wrong_bus"), copied))
check(all(bad_buses[k].get("wrong_bus") == 0 for k in bad_buses if k != "can3"), "and on no other bus")
check(bad_buses.get("can3", {}).get("frames") == ok_buses.get("can3", {}).get("frames"),
      "can3's devices were handed the same frames as without them (%s, %s)" %
      (bad_buses.get("can3", {}).get("frames"), ok_buses.get("can3", {}).get("frames")))
check(ok_onsets and bad_onsets == ok_onsets, "the same contacts found with them as without: %s, %s" %
      (bad_onsets, ok_onsets))
print("wrong bus: %d failures" % len(fails))
sys.exit(1 if fails else 0)
