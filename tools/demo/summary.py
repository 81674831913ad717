#!/usr/bin/env python3
"""Contacts contactd found, against the simulator's ground truth.

  summary.py LCM_LOG SCENARIO_DIR [--config rig.yaml] [--offset K] [--json OUT] [--label NAME]

For every true contact of the scenario (SCENARIO_DIR/meta.json "forces",
SCENARIO_DIR/truth.jsonl per tick) it finds the first contact episode
contactd declared on the same segment while the true force was on, and
reports: the link found (and whether it is the true one), the point error
(|found - true| in the base frame at the same tick; median, 90th percentile
and max over the localized messages, mm), and the detection delay in ticks,
counted from the tick where the true |f| first reached the segment's
detection threshold (contact.segments.<seg>.force_on, else
contact.defaults.force_on, else the core's 10 N default) and from the tick
the force began. Episodes no true contact explains are false positives.

Ticks: contactd's tick k_daemon maps to the simulator's tick k = k_daemon +
OFFSET. Offline (contactd --replay) the daemon's tick 0 is the log's first
frame, so OFFSET is 0. Live, the daemon counts from its own start: the demo
passes OFFSET = (sim tick at which the offline run reached RUNNING) - (live
tick at which the live run reached RUNNING), good to about a tick.
"""
import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))

import lcm  # noqa: E402
from contactd import contacts_t, status_t  # noqa: E402


def thresholds(config):
    on = {}
    default = 10.0
    names = {"status": "CONTACTD_STATUS", "contacts": "CONTACTD_CONTACTS"}
    if config and os.path.exists(config):
        import yaml
        with open(config) as fh:
            doc = yaml.safe_load(fh) or {}
        c = doc.get("contact") or {}
        default = float((c.get("defaults") or {}).get("force_on", default))
        for seg, v in (c.get("segments") or {}).items():
            if isinstance(v, dict) and "force_on" in v:
                on[seg] = float(v["force_on"])
        ch = (doc.get("lcm") or {}).get("channels") or {}
        names = {k: ch.get(k, v) for k, v in names.items()}
    return on, default, names


def running_tick(path, channel="CONTACTD_STATUS"):
    """Tick of the first transition into RUNNING in an LCM log, or None."""
    log = lcm.EventLog(path, "r")
    t = None
    for ev in log:
        if ev.channel == channel:
            s = status_t.decode(ev.data)
            if s.state == status_t.STATE_RUNNING:
                t = s.transition_tick
                break
    log.close()
    return t


def live_health(path, timing, channel):
    """Did the live run keep its 8 kHz and did the replayer keep its pace?
    From the daemon's last status in the log and contactd-replay's report."""
    last = None
    log = lcm.EventLog(path, "r")
    for ev in log:
        if ev.channel == channel:
            last = status_t.decode(ev.data)
    log.close()
    rep = {}
    if timing and os.path.exists(timing):
        with open(timing) as fh:
            rep = json.load(fh)
    h = {"ticks": last.tick if last else None, "overruns": last.overruns if last else None,
         "wake_p99_us": last.wake_p99_ns / 1e3 if last else None,
         "compute_p99_us": last.compute_p99_ns / 1e3 if last else None,
         "ring_drops": last.ring_drops if last else None,
         "final_state": last.state_name if last else None,
         "replay_late_p99_us": rep.get("late_p99_us"), "replay_unsent": rep.get("unsent"),
         "replay_wall_s": rep.get("wall_s")}
    bad = []
    if last is None:
        bad.append("no status received")
    else:
        if last.tick and last.overruns > 0.001 * last.tick:
            bad.append(f"{last.overruns} overruns in {last.tick} ticks")
    if rep.get("late_p99_us") is not None and rep["late_p99_us"] > 1000:
        bad.append(f"replayer late by {rep['late_p99_us'] / 1e6:.2f} s (p99)")
    if not rep:
        bad.append("the replayer did not finish (stopped at the demo's time limit: it could not keep pace)")
    h["ok"] = not bad
    h["problems"] = bad
    print("live run: %s ticks, %s overruns, wake-up p99 %s us, compute p99 %s us, ring drops %s, replay late p99 %s us"
          % (h["ticks"], h["overruns"], h["wake_p99_us"], h["compute_p99_us"], h["ring_drops"],
             h["replay_late_p99_us"]))
    if bad:
        print("live run DEGRADED: " + "; ".join(bad) + ".")
        print("  The live figures below are not meaningful on this machine; the offline replay of the same")
        print("  log through the same code path (contactd --replay) is the reference result here.")
    else:
        print("live run healthy: the loop kept its rate and the replayer its pace.")
    return h


def pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return None
    i = min(len(xs) - 1, max(0, int(math.ceil(q * len(xs))) - 1))
    return xs[i]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("log")
    ap.add_argument("scenario")
    ap.add_argument("--config", default=os.path.join(REPO, "config", "rig.yaml"))
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--json")
    ap.add_argument("--label", default="")
    ap.add_argument("--timing", help="contactd-replay's --json report: judge the live run's health")
    a = ap.parse_args()

    on, on_default, ch = thresholds(a.config)
    with open(os.path.join(a.scenario, "meta.json")) as fh:
        meta = json.load(fh)
    forces = {f["name"]: dict(f) for f in meta.get("forces", [])}
    truth = {}              # name -> {k: (point, |f|)}
    for line in open(os.path.join(a.scenario, "truth.jsonl")):
        if '"contacts":[{' not in line:
            continue
        row = json.loads(line)
        for c in row["contacts"]:
            f = math.sqrt(sum(x * x for x in c["force_base"]))
            truth.setdefault(c["name"], {})[row["k"]] = (c["point_base"], f)
    for name, f in forces.items():
        ks = truth.get(name, {})
        thr = on.get(f["segment"], on_default)
        f["threshold"] = thr
        active = sorted(k for k, (_, m) in ks.items() if m > 0)
        f["k_start"] = active[0] if active else None
        f["k_end"] = active[-1] if active else None
        above = [k for k in active if ks[k][1] >= thr]
        f["k_threshold"] = above[0] if above else None
        f["max_force"] = max((m for _, m in ks.values()), default=0.0)

    # contactd's episodes, keyed by (segment, onset tick)
    eps = {}
    log = lcm.EventLog(a.log, "r")
    nmsg = 0
    for ev in log:
        if ev.channel != ch["contacts"]:
            continue
        m = contacts_t.decode(ev.data)
        nmsg += 1
        for c in m.contacts:
            e = eps.setdefault((c.segment, c.onset_tick), {"segment": c.segment, "onset": c.onset_tick,
                                                           "links": {}, "samples": [], "last": m.tick})
            e["last"] = m.tick
            e["links"][c.link] = e["links"].get(c.link, 0) + 1
            if c.flags & 1:
                e["samples"].append((m.tick + a.offset, list(c.point_base)))
    log.close()

    used = set()
    rows = []
    for name, f in forces.items():
        cands = [e for key, e in sorted(eps.items(), key=lambda kv: kv[0][1])
                 if e["segment"] == f["segment"] and key not in used and f["k_start"] is not None
                 and f["k_start"] - 100 <= e["onset"] + a.offset <= f["k_end"]]
        row = {"contact": name, "segment": f["segment"], "true_link": f["link"], "threshold_N": f["threshold"],
               "true_max_force_N": f["max_force"], "found": bool(cands)}
        if cands:
            e = cands[0]
            used.add((e["segment"], e["onset"]))
            link = max(e["links"].items(), key=lambda kv: kv[1])[0] if e["links"] else ""
            errs = []
            for k, p in e["samples"]:
                t = truth[name].get(k)
                if t:
                    errs.append(1e3 * math.sqrt(sum((x - y) ** 2 for x, y in zip(p, t[0]))))
            k_on = e["onset"] + a.offset
            row.update({
                "link": link, "link_ok": link == f["link"],
                "onset_tick_sim": k_on,
                "delay_ticks_from_threshold": (k_on - f["k_threshold"]) if f["k_threshold"] is not None else None,
                "delay_ticks_from_start": k_on - f["k_start"],
                "localized_messages": len(e["samples"]),
                "point_error_mm_median": pct(errs, 0.5), "point_error_mm_p90": pct(errs, 0.9),
                "point_error_mm_max": max(errs) if errs else None,
            })
        rows.append(row)
    false_pos = [{"segment": e["segment"], "onset_tick_sim": e["onset"] + a.offset,
                  "links": sorted(e["links"])} for key, e in eps.items() if key not in used]

    health = live_health(a.log, a.timing, ch["status"]) if a.timing else None

    title = f"contacts found against the truth{(' (' + a.label + ')') if a.label else ''}"
    print(title)
    print("  %-11s %-8s %-12s %-12s %5s %9s %9s %9s %9s" % ("contact", "segment", "true link", "link found",
                                                         "ok", "err mm", "p90 mm", "delay*", "delay**"))
    for r in rows:
        if not r["found"]:
            print("  %-11s %-8s %-12s %-12s %5s" % (r["contact"], r["segment"], r["true_link"], "NOT FOUND", "no"))
            continue
        f = lambda x, s="%.1f": ("-" if x is None else s % x)  # noqa: E731
        print("  %-11s %-8s %-12s %-12s %5s %9s %9s %9s %9s" % (
            r["contact"], r["segment"], r["true_link"], r["link"] or "-", "yes" if r["link_ok"] else "NO",
            f(r["point_error_mm_median"]), f(r["point_error_mm_p90"]),
            f(r["delay_ticks_from_threshold"], "%d"), f(r["delay_ticks_from_start"], "%d")))
    print("  * detection delay in ticks (125 us) from the true force reaching the segment's force_on")
    print("  ** from the true force's first tick; err = median point error over the localized ticks")
    print(f"  false positives: {len(false_pos)}" + ("" if not false_pos else " " + json.dumps(false_pos)))
    found = sum(r["found"] for r in rows)
    print(f"  {found} of {len(rows)} contacts found, {nmsg} contacts messages, tick offset {a.offset}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"label": a.label, "offset": a.offset, "health": health, "contacts": rows, "false_positives": false_pos,
                       "contacts_messages": nmsg}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
