#!/usr/bin/env python3
"""Contacts contactd found, against the simulator's ground truth.

  summary.py LCM_LOG SCENARIO_DIR [--config rig.yaml] [--offset K] [--json OUT] [--label NAME]

For every true contact of the scenario (SCENARIO_DIR/meta.json "forces",
SCENARIO_DIR/truth.jsonl per tick) it finds the first contact episode
contactd declared on the same segment while the true force was on, and
reports: the link found (and whether it is the true one), the point error
(|found - true| in the base frame at the same tick; median, 90th percentile
and max over the localized messages, mm), and the detection delay in ticks,
counted from the first tick at which the true external wrench on the segment
exceeded the detector's thresholds -- |f| > force_on or |m| > moment_on, the
moment taken about the segment's sensor origin, as the core's detector does
(contact.segments.<seg>, else contact.defaults, else the core's defaults 10 N
and 3 N m) -- and from the tick the force began. Truth rows without the
segment wrenches fall back to |f| of the contact against force_on. Episodes no
true contact explains are false positives. The joint check's false flags:
messages localized on the true link that still carry link_mismatch (the
check contradicting a right localization), counted per contact and in total.

Ticks: contactd's tick k_daemon maps to the simulator's tick k = k_daemon *
SCALE + OFFSET, SCALE the simulator's rate over the daemon's (the loop rate
its status messages carry; 1 on the reference rig, 8 on rig_cots). Offline
(contactd --replay) the daemon's tick 0 is the log's first frame, so OFFSET
is 0. Live, the daemon counts from its own start: the demo
passes OFFSET = (sim tick at which the offline run reached RUNNING) - (live
tick at which the live run reached RUNNING), good to about a tick.
"""
import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "common"))
from contactd_tools import REPO  # noqa: E402
sys.path.insert(0, os.path.join(REPO, "wire"))     # wire/lcmlog.py: the LCM log reader
import lcmlog  # noqa: E402
from contactd_tools import messages as cm  # noqa: E402
from contactd_tools import model as cdmodel  # noqa: E402

contacts_t, status_t = cm.contacts_t, cm.status_t


def messages(path, cls):
    """The cls messages of an LCM log, in log order (the damaged skipped)."""
    log = lcmlog.Log(path)
    out = [m for m in (cm.decode(cls, log.data(i)) for i in log.events_of(cls)) if m is not None]
    log.close()
    return out


def thresholds(path):
    """Per-segment (force_on, moment_on) in force at the start of the log:
    the first status message's (what the daemon read from its
    configuration, the same for every program)."""
    for s in messages(path, status_t):
        return {n: (s.force_on[i], s.moment_on[i]) for i, n in enumerate(s.segment_names)}
    return {}


def loop_rate(path):
    """The daemon's loop rate (Hz) from the log's first status message, or 0."""
    for s in messages(path, status_t):
        return float(s.rate_hz)
    return 0.0


class SensorOrigins:
    """Base-frame origin of a sensor's frame (its joint's child link) at q,
    by the tools' one forward kinematics (contactd_tools.model)."""

    def __init__(self, model, joint_names):
        self.model = model
        self.link = {s["name"]: s["link"] for s in model.segments}
        self.joint_names = joint_names

    def at(self, sensor, q):
        if self.link.get(sensor) is None:
            return None
        return self.model.poses(dict(zip(self.joint_names, q)))[self.link[sensor]][1]


def running_tick(path):
    """Tick of the first transition into RUNNING in an LCM log, or None."""
    for s in messages(path, status_t):
        if s.state == status_t.STATE_RUNNING:
            return s.transition_tick
    return None


# contact_t flags worth a note in the table (raised at least once in the episode)
FLAG_NOTES = [(2, "not_pure_force"), (4, "line_misses"), (8, "link_mismatch"), (64, "grazing")]


def live_health(path, timing):
    """Did the live run keep its 8 kHz and did the replayer keep its pace?
    From the daemon's last status in the log and contactd-replay's report."""
    sts = messages(path, status_t)
    last = sts[-1] if sts else None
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

    try:
        model = cdmodel.load(a.config)
        on = thresholds(a.log)
    except (cdmodel.ModelError, lcmlog.LogError) as e:
        sys.exit(f"summary: {e}")
    on_default = (float("inf"), float("inf"))
    with open(os.path.join(a.scenario, "meta.json")) as fh:
        meta = json.load(fh)
    forces = {f["name"]: dict(f) for f in meta.get("forces", [])}
    sim_rate = float(meta.get("rate_hz", 8000))
    rate = loop_rate(a.log)
    scale = int(round(sim_rate / rate)) if rate > 0 else 1
    tick_us = 1e6 / sim_rate
    truth = {}              # name -> {k: (point, |f|)}
    rows_by_k = {}          # k -> (q, segment wrenches) of the ticks with a contact
    for line in open(os.path.join(a.scenario, "truth.jsonl")):
        if '"contacts":[{' not in line:
            continue
        row = json.loads(line)
        if "segments" in row and "q" in row:
            rows_by_k[row["k"]] = (row["q"], row["segments"])
        for c in row["contacts"]:
            f = math.sqrt(sum(x * x for x in c["force_base"]))
            truth.setdefault(c["name"], {})[row["k"]] = (c["point_base"], f)
    origins = None
    if rows_by_k:
        origins = SensorOrigins(model, meta.get("joints", []))

    def trips(seg, k, fmag, thr):
        """Would the true wrench on seg at tick k trip the detector?"""
        r = rows_by_k.get(k)
        if r is None or seg not in r[1] or origins is None:
            return fmag > thr[0]
        w = r[1][seg]
        fs = w[:3]
        if math.sqrt(sum(x * x for x in fs)) > thr[0]:
            return True
        p = origins.at(seg, r[0])
        if p is None:
            return False
        m = [w[3] - (p[1] * fs[2] - p[2] * fs[1]), w[4] - (p[2] * fs[0] - p[0] * fs[2]),
             w[5] - (p[0] * fs[1] - p[1] * fs[0])]
        return math.sqrt(sum(x * x for x in m)) > thr[1]

    for name, f in forces.items():
        ks = truth.get(name, {})
        thr = on.get(f["segment"], on_default)
        f["threshold"] = thr
        active = sorted(k for k, (_, m) in ks.items() if m > 0)
        f["k_start"] = active[0] if active else None
        f["k_end"] = active[-1] if active else None
        f["k_threshold"] = next((k for k in active if trips(f["segment"], k, ks[k][1], thr)), None)
        f["max_force"] = max((m for _, m in ks.values()), default=0.0)

    # contactd's episodes, keyed by (segment, onset tick)
    eps = {}
    nmsg = 0
    for m in messages(a.log, contacts_t):
        nmsg += 1
        for c in m.contacts:
            e = eps.setdefault((c.segment, c.onset_tick), {"segment": c.segment, "onset": c.onset_tick,
                                                           "links": {}, "samples": [], "last": m.tick,
                                                           "flags": 0, "checked": {}})
            e["last"] = m.tick
            e["flags"] |= c.flags
            e["links"][c.link] = e["links"].get(c.link, 0) + 1
            if c.flags & 512:  # FLAG_JOINT_CHECKED: (checked, flagged) per link
                n_chk, n_flag = e["checked"].get(c.link, (0, 0))
                e["checked"][c.link] = (n_chk + 1, n_flag + (1 if c.flags & 8 else 0))
            if c.flags & 1:
                e["samples"].append((m.tick * scale + a.offset, list(c.point_base)))

    used = set()
    rows = []
    for name, f in forces.items():
        cands = [e for key, e in sorted(eps.items(), key=lambda kv: kv[0][1])
                 if e["segment"] == f["segment"] and key not in used and f["k_start"] is not None
                 and f["k_start"] - 100 <= e["onset"] * scale + a.offset <= f["k_end"]]
        row = {"contact": name, "segment": f["segment"], "true_link": f["link"], "threshold_N": f["threshold"][0],
               "threshold_Nm": f["threshold"][1], "k_threshold": f["k_threshold"], "k_start": f["k_start"],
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
            k_on = e["onset"] * scale + a.offset
            chk, flg = e["checked"].get(f["link"], (0, 0))
            row.update({
                "checked_on_true_link": chk, "false_flags": flg,
                "link": link, "link_ok": link == f["link"],
                "flags": [n for b, n in FLAG_NOTES if e["flags"] & b],
                "onset_tick_sim": k_on,
                "delay_ticks_from_threshold": (k_on - f["k_threshold"]) if f["k_threshold"] is not None else None,
                "delay_ticks_from_start": k_on - f["k_start"],
                "delay_ms_from_threshold": (k_on - f["k_threshold"]) * tick_us * 1e-3
                if f["k_threshold"] is not None else None,
                "delay_ms_from_start": (k_on - f["k_start"]) * tick_us * 1e-3,
                "localized_messages": len(e["samples"]),
                "point_error_mm_median": pct(errs, 0.5), "point_error_mm_p90": pct(errs, 0.9),
                "point_error_mm_max": max(errs) if errs else None,
            })
        rows.append(row)
    false_pos = [{"segment": e["segment"], "onset_tick_sim": e["onset"] * scale + a.offset,
                  "links": sorted(e["links"])} for key, e in eps.items() if key not in used]

    health = live_health(a.log, a.timing) if a.timing else None
    if health is not None and not health["ok"]:
        # A loop that overran cannot be aligned with the simulation by tick, so
        # a truth table would be noise: say what was seen instead.
        print(f"contacts seen{(' (' + a.label + ')') if a.label else ''}, not aligned with the truth:")
        for key, e in sorted(eps.items(), key=lambda kv: kv[0][1]):
            links = ", ".join(f"{l or '(no point)'} x{n}" for l, n in sorted(e["links"].items()))
            print(f"  {e['segment']:8s} from tick {e['onset']}: {links}")
        if not eps:
            print("  none")
        if a.json:
            with open(a.json, "w") as fh:
                json.dump({"label": a.label, "offset": a.offset, "health": health, "aligned": False,
                           "episodes": [{"segment": e["segment"], "onset_tick": e["onset"], "links": e["links"]}
                                        for e in eps.values()], "contacts_messages": nmsg}, fh, indent=1)
        return 0

    title = f"contacts found against the truth{(' (' + a.label + ')') if a.label else ''}"
    print(title)
    print("  %-11s %-8s %-12s %-12s %5s %9s %9s %9s %9s  %s" % ("contact", "segment", "true link", "link found",
                                                             "ok", "err mm", "p90 mm", "delay*", "delay**", "flags"))
    for r in rows:
        if not r["found"]:
            print("  %-11s %-8s %-12s %-12s %5s" % (r["contact"], r["segment"], r["true_link"], "NOT FOUND", "no"))
            continue
        f = lambda x, s="%.1f": ("-" if x is None else s % x)  # noqa: E731
        print("  %-11s %-8s %-12s %-12s %5s %9s %9s %9s %9s  %s" % (
            r["contact"], r["segment"], r["true_link"], r["link"] or "-", "yes" if r["link_ok"] else "NO",
            f(r["point_error_mm_median"]), f(r["point_error_mm_p90"]),
            f(r["delay_ticks_from_threshold"], "%d"), f(r["delay_ticks_from_start"], "%d"),
            ",".join(r["flags"]) or "-"))
    chk = sum(r.get("checked_on_true_link", 0) for r in rows)
    ff = sum(r.get("false_flags", 0) for r in rows)
    print("  * detection delay in simulator ticks (%g us) from the true segment wrench exceeding force_on or moment_on"
          % tick_us)
    print("  ** from the true force's first tick; err = median point error over the localized ticks")
    print(f"  false positives: {len(false_pos)}" + ("" if not false_pos else " " + json.dumps(false_pos)))
    print(f"  false flags: {ff} of {chk} joint-checked messages on the true link carry link_mismatch")
    found = sum(r["found"] for r in rows)
    print(f"  {found} of {len(rows)} contacts found, {nmsg} contacts messages, tick offset {a.offset}"
          + (f", {scale} simulator ticks per contactd tick" if scale != 1 else ""))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"label": a.label, "offset": a.offset, "health": health, "contacts": rows, "false_positives": false_pos,
                       "contacts_messages": nmsg}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
