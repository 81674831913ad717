#!/usr/bin/env python3
"""The wrong-bus check of tests/unit/daemon/test_wrong_bus.c, on a scenario
in DIR (contactd-sim's can.log): the log as it is (the negative control) and
with a copy of every frame of MESSAGE on BUS's interface IFACE, both replayed
by contactd with CONFIG; DBC names MESSAGE's id (cantools, an independent
reader). Without them: the reference rig's WRIST_HUB copied onto can3.
With --own, the log must also hold frames contactd itself sends on its buses
(a CANopen master's SYNC and NMT start, polls, start commands): they are
frames of their bus, not of a wrong one. With --masked (the reference rig),
BASE_HUB's frames are given identifiers 0x100-0x10F (state bits in the
identifier, as some devices send them) and replayed with BASE_HUB under
id_mask 0x7F0: all of them are can0's, and without the mask none is.

  check_wrong_bus.py DIR [--own] [--masked] [CONFIG DBC MESSAGE IFACE BUS]"""
import json
import os
import subprocess
import sys

import cantools

args = [a for a in sys.argv[1:] if a not in ("--own", "--masked")]
own = "--own" in sys.argv[1:]
masked = "--masked" in sys.argv[1:]
d = args[0]
config, dbc, message, iface, target = (args[1:6] if len(args) >= 6 else
                                       ["config/rig.yaml", "config/rig.dbc", "WRIST_HUB", "vcan3", "can3"])
fails = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        fails.append(what)


msg_id = cantools.database.load_file(dbc).get_message_by_name(message).frame_id
src = os.path.join(d, "can.log")
bad = os.path.join(d, "wrong.log")
copied = 0
sent = {}
with open(src) as f, open(bad, "w") as g:
    for line in f:
        g.write(line)
        # "(t) iface id##flags data": a MESSAGE frame also appears on IFACE.
        t, ifn, frame = line.split()
        ident = int(frame.split("#")[0], 16)
        if ident == msg_id and ifn != iface:
            g.write("%s %s %s\n" % (t, iface, frame))
            copied += 1
        if ident in (0x000, 0x080, 0x7F0, 0x064):   # NMT, SYNC, the ATI's poll, the RFT's start
            sent[ident] = sent.get(ident, 0) + 1
check(copied > 100, "%d %s frames copied onto %s's interface" % (copied, message, target))
if own:
    check(sent.get(0x000, 0) >= 1 and sent.get(0x080, 0) > 100,
          "the log holds what contactd sends: NMT start, SYNC, polls, start commands (%s)" %
          {"0x%03X" % k: v for k, v in sorted(sent.items())})


def replay(log, tag, cfg=None):
    out = os.path.join(d, tag + ".jsonl")
    r = subprocess.run(["build/bin/contactd", "--quiet", "--config", cfg or config, "--replay", log,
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
check(bad_buses.get(target, {}).get("wrong_bus") == copied,
      "every copied frame refused on %s: %s of %d" % (target, bad_buses.get(target, {}).get("wrong_bus"), copied))
check(all(bad_buses[k].get("wrong_bus") == 0 for k in bad_buses if k != target), "and on no other bus")
check(bad_buses.get(target, {}).get("frames") == ok_buses.get(target, {}).get("frames"),
      "%s's devices were handed the same frames as without them (%s, %s)" %
      (target, bad_buses.get(target, {}).get("frames"), ok_buses.get(target, {}).get("frames")))
check(ok_onsets and bad_onsets == ok_onsets, "the same contacts found with them as without: %s, %s" %
      (bad_onsets, ok_onsets))

if masked:
    base = cantools.database.load_file(dbc).get_message_by_name("BASE_HUB").frame_id
    mlog = os.path.join(d, "masked.log")
    moved = 0
    with open(src) as f, open(mlog, "w") as g:
        for line in f:
            t, ifn, frame = line.split()
            ident, rest = frame.split("#", 1)
            if int(ident, 16) == base:
                ident = "%03X" % (base | moved % 16)   # the low bits change from frame to frame
                moved += 1
            g.write("%s %s %s#%s\n" % (t, ifn, ident, rest))
    text = open(config).read()
    here = os.path.abspath(os.path.dirname(config))
    for a, b in (("urdf: rig.urdf", "urdf: %s/rig.urdf" % here), ("dbc: rig.dbc", "dbc: %s/rig.dbc" % here),
                 ("messages: [BASE_HUB]", "messages: {BASE_HUB: {rate_hz: 8000, id_mask: 0x7F0}}")):
        check(text.count(a) == 1, "the masked configuration: '%s' once in %s" % (a, config))
        text = text.replace(a, b)
    mcfg = os.path.join(d, "masked.yaml")
    open(mcfg, "w").write(text)
    m_buses, m_onsets = replay(mlog, "masked", mcfg)
    check(moved > 1000 and m_buses.get("can0", {}).get("frames") == ok_buses.get("can0", {}).get("frames")
          and all(b.get("wrong_bus") == 0 for b in m_buses.values()),
          "id_mask 0x7F0: every one of %d BASE_HUB frames with state bits is can0's (%s frames, clean %s; wrong %s)" %
          (moved, m_buses.get("can0", {}).get("frames"), ok_buses.get("can0", {}).get("frames"),
           {k: v.get("wrong_bus") for k, v in m_buses.items()}))
    check(m_onsets == ok_onsets, "and the same contacts found: %s, %s" % (m_onsets, ok_onsets))
    n_buses, _ = replay(mlog, "unmasked")
    check(n_buses.get("can0", {}).get("wrong_bus") == moved - (moved + 15) // 16,
          "without the mask, those whose identifier is not BASE_HUB's are not can0's: %s of %d" %
          (n_buses.get("can0", {}).get("wrong_bus"), moved - (moved + 15) // 16))
print("wrong bus: %d failures" % len(fails))
sys.exit(1 if fails else 0)
