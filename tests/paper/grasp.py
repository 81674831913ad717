#!/usr/bin/env python3
"""The grasp scenario (tests/scenarios/grasp.yaml) against the
simulator's ground truth, from three offline replays of its CAN log through
contactd (the product's code path):

  commanded   with the cell controller's commands (set_payload at the grasp,
              clear_payload at the release: tests/scenarios/commands/grasp.yaml)
  none        the same log without any command
  identify    a tare before the grasp, the expected part at the grasp, then
              identify_payload at the pick pose and again at the place pose
              (tests/paper/grasp_identify.yaml)

Per run: contact episodes no true contact explains (false contacts), the
tool segment's residual force while the part is held (outside the true
contact) against its noise band (the largest in the same run while nothing
is held and nothing touches), and the true contact on the hand while the
part is held: detection delay, link, point error (mm, median/p90 over its
localized records). For the identify run: each identify_payload's values
against the part the simulator held. Writes OUTDIR/grasp.json and grasp.png.

    grasp.py SCENARIO_DIR OUTDIR COMMANDED.jsonl NONE.jsonl IDENTIFY.jsonl [--check]

--check exits 1 unless: no false contact with the commands, at least one
without; the held residual within the noise band; the true contact detected
and localized on the hand in both runs with commands.
"""
import json
import math
import os
import sys

import numpy as np

T0, LATENCY = 1700000000.0, 80e-6   # contactd-sim's log time base
GRACE = 400                          # ticks after a true contact in which its episode may end
# After a true contact the residual decays as exp(-K t): from 15 N to 2 mN in
# 9/K, at the rig's K = 60/s 0.15 s; the held residual is compared from then.
SETTLE_S = 0.15


def tick_of(t, rate):
    return int(round((t - T0 - LATENCY) * rate))


def read_truth(d):
    meta = json.load(open(os.path.join(d, "meta.json")))
    held, con = [], []
    for line in open(os.path.join(d, "truth.jsonl")):
        x = json.loads(line)
        held.append(bool(x["held"]))
        con.append(x["contacts"])
    return meta, np.array(held), con


def read_run(path, rate, nticks):
    f = np.full(nticks, np.nan)
    onsets, acks, records = [], [], []
    for line in open(path):
        if line.startswith('{"type":"residual"'):
            x = json.loads(line)
            k = tick_of(x["t"], rate)
            if 0 <= k < nticks:
                for s in x["sensors"]:
                    if s["name"] == "ee_ft" and s["valid"]:
                        f[k] = math.sqrt(sum(v * v for v in s["r_base"][:3]))
        elif line.startswith('{"type":"event"'):
            x = json.loads(line)
            if x["kind"] == "onset":
                onsets.append((x["segment"], x["tick"]))
        elif line.startswith('{"type":"ack"'):
            acks.append(json.loads(line))
        elif line.startswith('{"type":"contacts"') and '"segment":"ee_ft"' in line:
            x = json.loads(line)
            k = tick_of(x["t"], rate)
            for c in x["contacts"]:
                if c["segment"] == "ee_ft":
                    records.append((k, c))
    return f, onsets, acks, records


def analyse(name, path, meta, held, con, rate):
    n = len(held)
    f, onsets, acks, records = read_run(path, rate, n)
    # True contact episodes: name -> [segment, first tick, last tick].
    tep = {}
    for k, cs in enumerate(con):
        for x in cs:
            e = tep.setdefault(x["name"], [x["segment"], k, k])
            e[2] = k
    false = [(s, k) for s, k in onsets
             if not any(sg == s and a <= k <= b + GRACE for (sg, a, b) in tep.values())]
    det = {}
    for s, k in onsets:
        for nm, (sg, a, b) in tep.items():
            if sg == s and a <= k <= b + GRACE:
                det.setdefault(nm, k - a)
    touching = np.zeros(n, bool)
    settle = int(SETTLE_S * rate)
    for sg, a, b in tep.values():
        touching[a:min(n, b + settle)] = True
    start = int(0.3 * rate)                       # INIT and the observer's start behind
    idx = np.arange(n)
    free = (~held) & (~touching) & (idx >= start) & np.isfinite(f)
    hold = held & (~touching) & np.isfinite(f)
    band = float(np.nanmax(f[free])) if free.any() else float("nan")
    held_max = float(np.nanmax(f[hold])) if hold.any() else float("nan")
    held_rms = float(np.sqrt(np.nanmean(f[hold] ** 2))) if hold.any() else float("nan")
    contacts = {}
    for nm, (sg, a, b) in tep.items():
        errs, links = [], {}
        for k, c in records:
            if a <= k <= b and 0 <= k < n and "localized" in c["flags"]:
                tc = [x for x in con[k] if x["name"] == nm]
                if tc:
                    errs.append(1000 * float(np.linalg.norm(np.array(c["point_base"]) -
                                                            np.array(tc[0]["point_base"]))))
                    links[c["link"]] = links.get(c["link"], 0) + 1
        truth_link = next(x["link"] for cs in con for x in cs if x["name"] == nm)
        contacts[nm] = {
            "segment": sg, "link": truth_link, "detected": nm in det,
            "delay_ms": 1000.0 * det[nm] / rate if nm in det else None,
            "localized_records": len(errs),
            "links_found": links,
            "point_error_mm_median": float(np.median(errs)) if errs else None,
            "point_error_mm_p90": float(np.percentile(errs, 90)) if errs else None,
        }
    false_s = 0.0
    return {"false_contacts": len(false), "false_onsets": [{"segment": s, "t": k / rate} for s, k in false],
            "tool_residual_free_max_N": band, "tool_residual_held_max_N": held_max,
            "tool_residual_held_rms_N": held_rms, "contacts": contacts,
            "acks": [{"command": a["command"], "success": a["success"], "reason": a["reason"],
                      "values": a["values"]} for a in acks], "_f": f}


def main():
    args = [a for a in sys.argv[1:] if a != "--check"]
    check = "--check" in sys.argv
    if len(args) != 5:
        sys.exit(__doc__)
    scen, outdir, p_cmd, p_none, p_id = args
    meta, held, con = read_truth(scen)
    rate = meta["rate_hz"]
    part = meta["grasps"][0]
    res = {"part": part}
    for name, path in (("commanded", p_cmd), ("none", p_none), ("identify", p_id)):
        res[name] = analyse(name, path, meta, held, con, rate)
    print(f"grasp: a {part['mass']:g} kg part held {part['attach']:g}-{part['release']:g} s, "
          f"a push on the hand while held (contactd --replay against the truth):")
    for name, label in (("commanded", "payload set at the grasp"), ("none", "no payload command"),
                        ("identify", "payload weighed (identify_payload)")):
        r = res[name]
        print(f"  {label:36s} false contacts {r['false_contacts']}"
              + (f" (first at {r['false_onsets'][0]['t']:.3f} s)" if r["false_onsets"] else "")
              + f"; tool residual held {r['tool_residual_held_max_N']:.2f} N max "
              f"({r['tool_residual_held_rms_N']:.2f} rms) vs {r['tool_residual_free_max_N']:.2f} N free")
        for nm, c in r["contacts"].items():
            if c["detected"]:
                print(f"      true contact {nm} on {c['link']}: detected {c['delay_ms']:.1f} ms after onset"
                      + (f", localized on {max(c['links_found'], key=c['links_found'].get)}, point error "
                         f"{c['point_error_mm_median']:.1f}/{c['point_error_mm_p90']:.1f} mm (median/p90)"
                         if c["point_error_mm_median"] is not None else ", not localized"))
            else:
                print(f"      true contact {nm} on {c['link']}: NOT detected")
    ids = []
    truth_com = np.array(part["com"])
    for a in res["identify"]["acks"]:
        if a["command"] != "identify_payload":
            continue
        e = {"success": a["success"], "reason": a["reason"]}
        if a["success"]:
            v = a["values"]
            e["mass"] = v[0]
            e["com"] = v[1:4]
            e["mass_error_pct"] = 100 * abs(v[0] - part["mass"]) / part["mass"]
            e["com_error_mm"] = 1000 * float(np.linalg.norm(np.array(v[1:4]) - truth_com))
            print(f"  identify_payload: {v[0]:.4f} kg ({e['mass_error_pct']:.3f} % off), com error "
                  f"{e['com_error_mm']:.1f} mm -- {a['reason'].split(' from ', 1)[-1]}")
        else:
            print(f"  identify_payload: {a['reason']}")
        ids.append(e)
    res["identifications"] = ids
    # Figure: the tool segment's residual force in the runs with and without commands.
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        t = np.arange(len(held)) / rate
        fig, ax = plt.subplots(figsize=(9, 3.6))
        ax.plot(t, res["none"]["_f"], lw=0.8, color="tab:red", label="no payload command")
        ax.plot(t, res["commanded"]["_f"], lw=0.8, color="tab:blue", label="set_payload at the grasp")
        ax.axvspan(part["attach"], part["release"], color="0.9", label="part held")
        thr = 8.0
        ax.axhline(thr, color="k", ls="--", lw=0.7, label="ee_ft force_on")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tool segment |f| (N)")
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, "grasp.png"), dpi=120)
    except ImportError:
        print("  (matplotlib missing: no grasp.png)")
    for name in ("commanded", "none", "identify"):
        del res[name]["_f"]
    json.dump(res, open(os.path.join(outdir, "grasp.json"), "w"), indent=1)
    print(f"  (written to {outdir}/grasp.json, grasp.png)")
    if check:
        c, nn = res["commanded"], res["none"]
        bad = []
        if c["false_contacts"]:
            bad.append("false contacts with the payload set")
        if not nn["false_contacts"]:
            bad.append("no contact reported without the payload")
        if not c["tool_residual_held_max_N"] <= c["tool_residual_free_max_N"]:
            bad.append("tool residual out of its noise band while held")
        for r in (c, res["identify"]):
            for nm, k in r["contacts"].items():
                if not k["detected"] or k["point_error_mm_median"] is None:
                    bad.append(f"true contact {nm} not detected and localized")
        if bad:
            sys.exit("grasp.py: " + "; ".join(bad))


if __name__ == "__main__":
    main()
