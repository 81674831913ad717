#!/usr/bin/env python3
"""Plots from a contactd LCM log (lcm-logger's, or the daemon's --lcm-log):

  residuals.png       joint residuals; each F/T sensor's residual force and moment (base frame)
  wrenches.png        each F/T sensor's measured wrench (sensor frame)
  contacts_time.png   contact points (base frame, mm) and force magnitude over time, per segment,
                      with the simulator's truth when --truth is given
  contacts_robot.png  the robot at the first contact's configuration, with every contact point
                      found and its force direction
  summary.json        what was read: message counts, time span, contact episodes

  contactd_plots.py LOG [--out DIR] [--config rig.yaml] [--truth truth.jsonl]

The robot is the model as contactd loads the configuration (`contactd-model
info`), the segment colours those of every picture the tools make
(contactd-view, the MCAP, the Rerun recording); messages are known by their
type, whatever their channel. Times are the messages' own utime (tick time:
the log's time in replay mode), in seconds from the first residual.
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

import numpy as np  # noqa: E402
import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MAX_POINTS = 6000      # residuals plotted (lines of more points than pixels only cost time)
FORCE_SCALE = 0.01     # m of arrow per N in contacts_robot.png


class Msg:
    """A decoded message's fields as attributes (the plots read them so)."""

    def __init__(self, d):
        self.__dict__.update(d)


def read_log(path):
    """(residuals sampled to at most MAX_POINTS and their total count,
    contacts, status): contacts_t and status_t whole, residual_t read in
    columns. Raises lcmlog.LogError with one line."""
    log = lcmlog.Log(path)
    ri = log.events_of(cm.residual_t)
    bad = 0
    res = cm.columns(log, np.unique(np.r_[ri[:: max(1, len(ri) // MAX_POINTS)], ri[-1:]]), cm.residual_t)
    bad += len(res["_bad"])
    rows = []
    T = len(res["_index"])
    for i in range(T):
        d = {}
        for name in cm.residual_t.__slots__:
            v = res[name]
            d[name] = v[i].tolist() if isinstance(v, np.ndarray) and len(v) == T else v
        rows.append(Msg(d))
    out = {}
    for kind, cls in (("contacts", cm.contacts_t), ("status", cm.status_t)):
        out[kind] = []
        for i in log.events_of(cls):
            m = cm.decode(cls, log.data(i))
            if m is None:
                bad += 1
            else:
                out[kind].append(m)
    if bad:
        print(f"contactd_plots: {path}: {bad} events are not valid contactd messages: skipped", file=sys.stderr)
    problems = log.problems()
    n = len(ri)
    log.close()
    return rows, n, out["contacts"], out["status"], problems


def episodes(con, t0):
    """Contact episodes: one per (segment, onset_tick), from the contacts messages."""
    eps = {}
    for m in con:
        for k in m.contacts:
            key = (k.segment, k.onset_tick)
            e = eps.get(key)
            if e is None:
                e = eps[key] = {"segment": k.segment, "link": k.link, "onset_tick": k.onset_tick,
                                "start_s": (m.utime - t0) * 1e-6, "end_s": None, "points": [],
                                "max_force": 0.0, "messages": 0, "flags": 0}
            e["messages"] += 1
            e["end_s"] = (m.utime - t0) * 1e-6
            e["flags"] |= k.flags
            if k.link:
                e["link"] = k.link
            if k.flags & 1:
                e["points"].append(list(k.point_base))
            e["max_force"] = max(e["max_force"], math.sqrt(sum(x * x for x in k.force_base)))
    out = []
    for e in sorted(eps.values(), key=lambda e: (e["start_s"], e["segment"])):
        pts = e.pop("points")
        e["localized_messages"] = len(pts)
        e["mean_point_base"] = np.mean(pts, axis=0).tolist() if pts else None
        out.append(e)
    return out


def read_truth(path):
    """Simulator ground truth: JSON lines, one object per tick. Contacts are
    taken from a "contacts" list whose items carry "link" and "point_base"
    (or "point"), and a time "t" (s) or "utime" (us)."""
    rows = []
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if line:
                rows.append(json.loads(line))
    return rows


# ---- figures ----

def truth_wrenches(truth, res):
    """(t, {sensor: ticks x 6}) of the true external wrench behind each sensor
    (truth "sensors.<name>.ext_base"), on the residuals' time axis: truth tick
    k is taken as contactd tick k (true of contactd --replay)."""
    rows = [r for r in truth if "t" in r and "sensors" in r]
    rows = rows[:: max(1, len(rows) // 6000)]
    if not rows:
        return None
    shift = res[0].tick * res[0].dt
    tt = np.array([float(r["t"]) for r in rows]) - shift
    W = {}
    for name in res[0].sensor_names:
        if all(name in r["sensors"] and "ext_base" in r["sensors"][name] for r in rows):
            W[name] = np.array([r["sensors"][name]["ext_base"] for r in rows])
    return tt, W


def plot_residuals(res, t, out, truth_w=None):
    ns = res[0].nsensors
    fig, axes = plt.subplots(1 + ns, 2, figsize=(12, 2.6 * (1 + ns)), sharex=True, squeeze=False)
    gs = axes[0, 0].get_gridspec()
    for a in axes[0, :]:
        a.remove()
    aj = fig.add_subplot(gs[0, :])
    R = np.array([m.joint_residual for m in res])
    for j in range(res[0].njoints):
        aj.plot(t, R[:, j], lw=0.8, label=res[0].joint_names[j])
    aj.set_ylabel("joint residual (N·m)")
    # legends beside the axes: never over a curve
    aj.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0)
    aj.grid(alpha=0.3)
    W = np.array([m.residual_base for m in res])  # ticks x sensors x 6
    for s in range(ns):
        for c, lab in enumerate("xyz"):
            axes[1 + s, 0].plot(t, W[:, s, c], lw=0.8, label="f" + lab)
            axes[1 + s, 1].plot(t, W[:, s, 3 + c], lw=0.8, label="m" + lab)
        name = res[0].sensor_names[s]
        if truth_w and name in truth_w[1]:
            tt, TW = truth_w[0], truth_w[1][name]
            for c in range(3):
                axes[1 + s, 0].plot(tt, TW[:, c], "k--", lw=0.6, label="truth" if c == 0 else None)
                axes[1 + s, 1].plot(tt, TW[:, 3 + c], "k--", lw=0.6, label="truth" if c == 0 else None)
        axes[1 + s, 0].set_ylabel(f"{name}\nforce (N)")
        axes[1 + s, 1].set_ylabel("moment (N·m)")
        for a in axes[1 + s]:
            a.grid(alpha=0.3)
            a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.suptitle("contactd residuals (F/T residuals in the base frame%s)"
                 % (", dashed: true external wrench" if truth_w else ""))
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def plot_wrenches(res, t, out):
    ns = res[0].nsensors
    fig, axes = plt.subplots(ns, 2, figsize=(12, 2.6 * ns), sharex=True, squeeze=False)
    W = np.array([m.measured for m in res])
    for s in range(ns):
        for c, lab in enumerate("xyz"):
            axes[s, 0].plot(t, W[:, s, c], lw=0.8, label="f" + lab)
            axes[s, 1].plot(t, W[:, s, 3 + c], lw=0.8, label="m" + lab)
        axes[s, 0].set_ylabel(f"{res[0].sensor_names[s]}\nforce (N)")
        axes[s, 1].set_ylabel("moment (N·m)")
        for a in axes[s]:
            a.grid(alpha=0.3)
            a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.suptitle("measured F/T wrenches (sensor frame, observer convention)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def truth_series(truth, t0):
    """[(t, link, point, |f|)] from the truth rows (see read_truth)."""
    pts = []
    for r in truth:
        if "t" in r:
            tt = float(r["t"])
        elif "utime" in r:
            tt = (r["utime"] - t0) * 1e-6
        else:
            continue
        for c in r.get("contacts", []):
            p = c.get("point_base", c.get("point"))
            if p is not None:
                f = c.get("force_base")
                pts.append((tt, c.get("link", ""), p, math.sqrt(sum(x * x for x in f)) if f else float("nan")))
    return pts


def legend(ax, **kw):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0, **kw)


def plot_contacts_time(con, t0, duration, model, truth_pts, out):
    fig, axes = plt.subplots(4, 1, figsize=(11, 9), sharex=True)
    for seg in [s["name"] for s in model.segments]:
        col = model.colors[seg]
        ts, P, F = [], [], []
        for m in con:
            for k in m.contacts:
                if k.segment != seg:
                    continue
                ts.append((m.utime - t0) * 1e-6)
                P.append(list(k.point_base) if k.flags & 1 else [np.nan] * 3)
                F.append(math.sqrt(sum(x * x for x in k.force_base)))
        if not ts:
            continue
        P = np.array(P) * 1e3
        for c in range(3):
            axes[c].plot(ts, P[:, c], ".", ms=2, color=col, label=seg if c == 0 else None)
        axes[3].plot(ts, F, ".", ms=2, color=col, label=seg)
    if truth_pts:
        tt = [p[0] for p in truth_pts]
        TP = np.array([p[2] for p in truth_pts]) * 1e3
        for c in range(3):
            axes[c].plot(tt, TP[:, c], ".", color="0.6", ms=1, zorder=0, label="truth" if c == 0 else None)
        axes[3].plot(tt, [p[3] for p in truth_pts], ".", color="0.6", ms=1, zorder=0, label="truth")
    for c, lab in enumerate("xyz"):
        axes[c].set_ylabel(f"point {lab} (mm)")
        axes[c].grid(alpha=0.3)
    legend(axes[0])
    axes[3].set_ylabel("|f| (N)")
    axes[3].set_xlabel("t (s)")
    axes[3].grid(alpha=0.3)
    legend(axes[3])
    if not any(m.contacts for m in con):
        axes[0].text(0.5, 0.5, "no contacts in this log", transform=axes[0].transAxes, ha="center")
    axes[3].set_xlim(0, max(duration, 1e-3))     # the whole log, from its first residual
    fig.suptitle("contacts over time (base frame)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def plot_contacts_robot(res, con, t0, eps, model, truth_pts, out):
    fig = plt.figure(figsize=(8, 8))
    ax = fig.add_subplot(projection="3d")
    # the configuration at the first contact (else at the log's middle)
    when = eps[0]["start_s"] if eps else None
    ri = len(res) // 2
    if when is not None:
        ri = min(range(len(res)), key=lambda i: abs((res[i].utime - t0) * 1e-6 - when))
    m = res[ri]
    poses = model.poses(dict(zip(m.joint_names, m.q)))
    for j in model.tree:     # the kinematic tree, each link in its segment's colour
        pa, pb = poses[j.parent][1], poses[j.child][1]
        seg = model.link_segment.get(j.child)
        col = cdmodel.colors.tint(model.colors[seg]) if seg else cdmodel.colors.NO_SEGMENT
        ax.plot([pa[0], pb[0]], [pa[1], pb[1]], [pa[2], pb[2]], "-", color=col, lw=4, solid_capstyle="round")
    O = np.array([p for _, p in poses.values()])
    ax.scatter(O[:, 0], O[:, 1], O[:, 2], s=6, color="0.3")
    for m2 in con[:: max(1, len(con) // 400)]:
        for k in m2.contacts:
            if not k.flags & 1:
                continue
            p = np.array(k.point_base)
            ax.scatter([p[0]], [p[1]], [p[2]], s=6, color=model.colors.get(k.segment, "k"))
    for e in eps:
        if e["mean_point_base"] is None:
            continue
        p = np.array(e["mean_point_base"])
        ax.scatter([p[0]], [p[1]], [p[2]], s=60, color=model.colors.get(e["segment"], "k"), edgecolor="k",
                   label=f"{e['segment']} / {e['link'] or '?'} ({e['max_force']:.0f} N max)")
    # force of the last localized message of each episode, to scale, pointing at the point
    last = {}
    for m2 in con:
        for k in m2.contacts:
            if k.flags & 1:
                last[(k.segment, k.onset_tick)] = k
    for k in last.values():
        f = np.array(k.force_base)
        if np.linalg.norm(f) > 0:
            d = -FORCE_SCALE * f
            p = np.array(k.point_base)
            ax.quiver(p[0] + d[0], p[1] + d[1], p[2] + d[2], -d[0], -d[1], -d[2], color="k", lw=1)
    if truth_pts:
        TP = np.array([p[2] for p in truth_pts[:: max(1, len(truth_pts) // 200)]])
        ax.scatter(TP[:, 0], TP[:, 1], TP[:, 2], s=20, marker="x", color="k", label="truth")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    try:
        ax.set_box_aspect((1, 1, 1))
    except AttributeError:
        pass
    lim = ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()
    c = [sum(v) / 2 for v in lim]
    r = max(v[1] - v[0] for v in lim) / 2
    ax.set_xlim3d(c[0] - r, c[0] + r)
    ax.set_ylim3d(c[1] - r, c[1] + r)
    ax.set_zlim3d(max(0, c[2] - r) if c[2] - r > -0.2 else c[2] - r, c[2] + r)
    # the force scale: a 10 N arrow in a corner of the box
    x0, y0, z0 = c[0] - 0.9 * r, c[1] - 0.9 * r, max(0, c[2] - r) + 0.05 * r
    ax.quiver(x0, y0, z0, 10 * FORCE_SCALE, 0, 0, color="k", lw=1)
    ax.text(x0, y0, z0 + 0.04 * r, f"10 N (arrows: {FORCE_SCALE * 1000:.0f} mm per N)", fontsize=7)
    if eps or truth_pts:
        ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"contacts on the robot (q at t = {(m.utime - t0) * 1e-6:.2f} s)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def die(msg):
    print(f"contactd_plots: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser(description="plots from a contactd LCM log")
    ap.add_argument("log")
    ap.add_argument("--out", default="build/plots")
    ap.add_argument("--config", default=os.environ.get("CONTACTD_CONFIG") or os.path.join(REPO, "config", "rig.yaml"))
    ap.add_argument("--truth", help="simulator ground truth (JSON lines)")
    a = ap.parse_args()
    try:
        model = cdmodel.load(a.config)
    except cdmodel.ModelError as e:
        die(str(e))
    try:
        res, full_count, con, sta, problems = read_log(a.log)
    except lcmlog.LogError as e:
        die(str(e))
    if not res:
        die(f"{a.log}: no residual_t messages ({len(con)} contacts, {len(sta)} status messages)"
            + (f"; {problems}" if problems else ""))
    os.makedirs(a.out, exist_ok=True)
    t0 = res[0].utime
    eps = episodes(con, t0)
    first_tick, last_tick = res[0].tick, res[-1].tick
    duration = (res[-1].utime - t0) * 1e-6
    t = (np.array([m.utime for m in res], dtype=np.int64) - t0) * 1e-6
    try:
        truth = read_truth(a.truth) if a.truth else []
    except (OSError, ValueError) as e:
        die(f"{a.truth}: not the simulator's truth (JSON lines): {e}")
    truth_pts = truth_series(truth, t0)
    truth_w = truth_wrenches(truth, res) if truth else None
    files = []
    for name, fn in (("residuals.png", lambda p: plot_residuals(res, t, p, truth_w)),
                     ("wrenches.png", lambda p: plot_wrenches(res, t, p)),
                     ("contacts_time.png", lambda p: plot_contacts_time(con, t0, duration, model, truth_pts, p)),
                     ("contacts_robot.png", lambda p: plot_contacts_robot(res, con, t0, eps, model, truth_pts, p))):
        p = os.path.join(a.out, name)
        fn(p)
        files.append(p)
    summary = {
        "log": a.log,
        "residual": {"count": full_count, "first_tick": first_tick, "last_tick": last_tick,
                     "duration_s": duration, "joints": list(res[0].joint_names),
                     "sensors": list(res[0].sensor_names)},
        "contacts": {"messages": len(con), "episodes": eps},
        "status": {"count": len(sta), "last_state": sta[-1].state_name if sta else None},
        "segment_colors": model.colors,
        "files": files,
    }
    with open(os.path.join(a.out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    files.append(os.path.join(a.out, "summary.json"))
    print("contactd_plots: %d residuals, %d contacts messages (%d episodes), %d status; wrote %s"
          % (full_count, len(con), len(eps), len(sta), ", ".join(files)))
    if problems:     # what the log lacked, in one line naming it
        print(f"contactd_plots: {a.log}: {problems}: the sound events plotted", file=sys.stderr)


if __name__ == "__main__":
    main()
