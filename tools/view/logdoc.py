"""An LCM log made into what contactd-view's page draws, in columns (one
array per quantity, the page's time axis first), sent compressed:

- residual frames on a grid of RATE Hz by log time (the last message of
  each interval; the residuals' bandwidth is K/2pi, 8 Hz on the reference
  rig, so 100 Hz keeps their shape): q, joint residuals, each sensor's
  residual force (base frame) and validity, and each segment's wrench with
  its moment about the segment's sensor origin (the one forward kinematics
  of contactd_tools.model places the sensors);
- contacts on the same grid plus every message at which the set of
  contacts changes (onsets and releases are never decimated away);
- every status and every event (onsets, releases, transitions).

Times t are seconds from the first residual's tick time (utime).
"""
import math

import numpy as np

from contactd_tools import messages as msgs


def _list(a, digits=None):
    """A numpy array as JSON-ready lists, NaN as None."""
    a = np.asarray(a, dtype=float)
    if digits is not None:
        a = np.round(a, digits)
    out = a.tolist()

    def fix(v):
        if isinstance(v, list):
            return [fix(x) for x in v]
        return None if (v is None or not math.isfinite(v)) else v
    return fix(out) if not np.isfinite(a).all() else out


class LogDocument:
    MAX_FRAMES = 30000

    def __init__(self, log, model, rate=100.0, channels=None):
        self.path = log.path
        self.counts = {"residual": 0, "contacts": 0, "status": 0, "events": 0, "bad": 0}
        ch = channels or {}
        ri = log.events_of(msgs.residual_t, ch.get("residual"))
        ci = log.events_of(msgs.contacts_t, ch.get("contacts"))
        si = log.events_of(msgs.status_t, ch.get("status"))
        ei = log.events_of(msgs.event_t, ch.get("events"))
        self.counts.update(residual=len(ri), contacts=len(ci), status=len(si), events=len(ei))
        # Events on contactd's channels that are no contactd message: damage
        # or a crafted datagram the logger recorded.
        known = {c for c in (ch.get(k) for k in ("residual", "contacts", "status", "events")) if c}
        if known:
            on = np.isin(log.chan, [log.channel_id(c) for c in known])
            typed = np.zeros(len(log), bool)
            typed[np.concatenate([ri, ci, si, ei])] = True
            self.counts["bad"] += int((on & ~typed).sum())
        self.problems = log.problems()
        # the grid, by log time
        self.rate = rate
        if len(ri):
            span = (log.ts[ri[-1]] - log.ts[ri[0]]) * 1e-6
            if span * rate > self.MAX_FRAMES:
                self.rate = self.MAX_FRAMES / span
            step = 1e6 / self.rate
            b = (log.ts[ri] - log.ts[ri[0]]) // step
            last_of_bin = np.ones(len(ri), bool)
            last_of_bin[:-1] = b[1:] != b[:-1]
            last_of_bin[0] = True
            kept = ri[last_of_bin]
        else:
            kept = ri
        res = msgs.columns(log, kept, msgs.residual_t)
        self.counts["bad"] += len(res["_bad"])
        self.t0 = int(res["utime"][0]) if len(res["_index"]) else None
        self.frames = self._frames(res, model) if self.t0 is not None else None
        self.duration = float(res["utime"][-1] - self.t0) * 1e-6 if self.t0 is not None else 0.0
        t0 = self.t0 or 0
        self.contacts = []
        prev, prev_bin = None, None
        step = 1e6 / self.rate
        cons = []
        for i in msgs.contacts_to_keep(log, ci, step):
            m = msgs.decode(msgs.contacts_t, log.data(i))
            if m is None:
                self.counts["bad"] += 1
                continue
            cons.append(msgs.to_dict(m))
        for k, m in enumerate(cons):
            keys = msgs.contact_keys(m)
            b = math.floor((m["utime"] - t0) / step)
            nxt = math.floor((cons[k + 1]["utime"] - t0) / step) if k + 1 < len(cons) else None
            if keys != prev or nxt != b:
                m["t"] = (m["utime"] - t0) * 1e-6
                self.contacts.append(m)
            prev, prev_bin = keys, b
        self.status = []
        for i in si:
            m = msgs.decode(msgs.status_t, log.data(i))
            if m is None:
                self.counts["bad"] += 1
                continue
            d = msgs.to_dict(m)
            d["t"] = (d["utime"] - t0) * 1e-6
            self.status.append(d)
        self.events = []
        for i in ei:
            m = msgs.decode(msgs.event_t, log.data(i))
            if m is None:
                self.counts["bad"] += 1
                continue
            d = msgs.to_dict(m)
            d["t"] = (d["utime"] - t0) * 1e-6
            d["kind_name"] = msgs.EVENT_KINDS.get(d["kind"], str(d["kind"]))
            d["flag_names"] = msgs.flag_names(d["flags"])
            self.events.append(d)
        self.joint_names = list(res.get("joint_names", []))
        self.sensor_names = list(res.get("sensor_names", []))

    def _frames(self, res, model):
        """The residual frames in columns."""
        t = (res["utime"] - self.t0) * 1e-6
        jn, sn = list(res["joint_names"]), list(res["sensor_names"])
        q = np.array(res["q"], dtype=float)
        poses = model.poses({n: q[:, j] for j, n in enumerate(jn)}, n=len(t))
        seg_w = msgs.segment_wrench_columns(res, model.segments)
        segw = {}
        for s in model.segments:
            w = seg_w.get(s["name"])
            if w is None:
                continue
            ws = msgs.at_point(w, poses[s["link"]][1])
            segw[s["name"]] = {"force": _list(ws[:, :3]), "moment": _list(ws[:, 3:]),
                               "at": _list(poses[s["link"]][1])}
        rb = np.array(res["residual_base"], dtype=float)
        return {"t": _list(t), "utime": res["utime"].tolist(), "tick": res["tick"].tolist(),
                "state": res["state"].tolist(), "q": _list(q), "joint_residual": _list(res["joint_residual"]),
                "joint_valid": res["joint_valid"].astype(bool).tolist(),
                "sensor_force": _list(rb[:, :, :3]), "sensor_valid": res["sensor_valid"].astype(bool).tolist(),
                "sensor_age_us": res["sensor_age_us"].tolist(), "segment_wrench": segw,
                "joint_names": jn, "sensor_names": sn}

    def document(self):
        return {"path": self.path, "counts": self.counts, "problems": self.problems, "duration": self.duration,
                "rate": self.rate, "t0_utime": self.t0, "frames": self.frames, "contacts": self.contacts,
                "status": self.status, "events": self.events}
