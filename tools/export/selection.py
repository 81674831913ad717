"""What contactd-export writes, chosen from the log and computed in columns
(numpy, every kept frame at once), for both writers (mcap_out, rrd_out).

- Residual frames on a grid of RATE Hz of log time: the first message of
  each interval (0: every message). Each frame carries its log time (the
  logger's receive time, or the tick time in a replay's log) and its tick
  time (utime), every field of the message, each joint's transform at q,
  and each segment's wrench at its sensor (force, and moment about the
  sensor origin) with the detection levels then in force (the newest
  status message's force_on and moment_on).
- Contacts: every message at which the set of contacts changes (found
  without decoding the others: the set changes only with an event, which
  moves events_seq, or with a change of the message's length), and one per
  grid interval while a contact is on.
- Every status message and every event.
"""
import numpy as np

from contactd_tools import messages as msgs
from contactd_tools import model as cdmodel


def quat_mul(a, b):
    """Hamilton product of quaternions (x, y, z, w), stacks allowed."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b), -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz], axis=-1)


class Selection:
    def __init__(self, log, model, rate):
        self.counts = {"residual": 0, "contacts": 0, "status": 0, "events": 0, "bad": 0}
        self.problems = log.problems()
        ri = log.events_of(msgs.residual_t)
        ci = log.events_of(msgs.contacts_t)
        si = log.events_of(msgs.status_t)
        ei = log.events_of(msgs.event_t)
        self.counts.update(residual=len(ri), contacts=len(ci), status=len(si), events=len(ei))
        self.frames = None
        self.span_s = float(log.ts[-1] - log.ts[0]) * 1e-6 if len(log) else 0.0
        if not len(ri):
            return
        step = 1e6 / rate if rate > 0 else 0
        if step:
            b = (log.ts[ri] - log.ts[ri[0]]) // step
            first = np.ones(len(ri), bool)
            first[1:] = b[1:] != b[:-1]
            kept = ri[first]
        else:
            kept = ri
        res = msgs.columns(log, kept, msgs.residual_t)
        self.counts["bad"] += len(res["_bad"])
        if not len(res["_index"]):
            return
        self.status = self._decode_all(log, si, msgs.status_t)
        self.events = self._decode_all(log, ei, msgs.event_t)
        for e in self.events:
            e["kind_name"] = msgs.EVENT_KINDS.get(e["kind"], str(e["kind"]))
            e["flag_names"] = msgs.flag_names(e["flags"])
        self.contacts = self._contacts(log, ci, step)
        self.frames = self._frames(log, res, model)

    def _decode_all(self, log, idx, cls):
        out = []
        for i in idx:
            m = msgs.decode(cls, log.data(i))
            if m is None:
                self.counts["bad"] += 1
                continue
            d = msgs.to_dict(m)
            d["log_ns"] = int(log.ts[i]) * 1000
            out.append(d)
        return out

    def _contacts(self, log, ci, step):
        out, prev = [], None
        for i in msgs.contacts_to_keep(log, ci, step):
            m = msgs.decode(msgs.contacts_t, log.data(i))
            if m is None:
                self.counts["bad"] += 1
                continue
            d = msgs.to_dict(m)
            d["log_ns"] = int(log.ts[i]) * 1000
            keys = msgs.contact_keys(d)
            d["changed"] = keys != prev
            prev = keys
            out.append(d)
        return out

    def _frames(self, log, res, model):
        idx = res["_index"]
        T = len(idx)
        jn, sn = list(res["joint_names"]), list(res["sensor_names"])
        q = np.asarray(res["q"], dtype=float)
        qby = {n: q[:, j] for j, n in enumerate(jn)}
        poses = model.poses(qby, n=T)
        qv = model.joint_values(qby)
        # each joint's transform: translation and quaternion, T rows
        local = []
        for j in model.tree:
            q0 = np.array(cdmodel.quaternion(j.R0))
            v = np.broadcast_to(np.asarray(qv.get(j.name, 0.0), dtype=float), (T,))
            if j.type in ("revolute", "continuous"):
                h = v / 2
                qa = np.stack([j.axis[0] * np.sin(h), j.axis[1] * np.sin(h), j.axis[2] * np.sin(h), np.cos(h)], -1)
                quat = quat_mul(q0, qa)
                trans = np.broadcast_to(j.p0, (T, 3))
            elif j.type == "prismatic":
                quat = np.broadcast_to(q0, (T, 4))
                trans = j.p0 + v[:, None] * (j.R0 @ j.axis)
            else:
                quat = np.broadcast_to(q0, (T, 4))
                trans = np.broadcast_to(j.p0, (T, 3))
            local.append((j, np.ascontiguousarray(trans), np.ascontiguousarray(quat)))
        seg_w = msgs.segment_wrench_columns(res, model.segments)
        wrench = {}
        for s in model.segments:
            w = seg_w.get(s["name"])
            if w is None:
                continue
            wrench[s["name"]] = msgs.at_point(w, poses[s["link"]][1])
        # detection levels in force at each frame (the newest status before it)
        levels = {s["name"]: (np.full(T, np.nan), np.full(T, np.nan)) for s in model.segments}
        if self.status:
            st_ut = np.array([s["utime"] for s in self.status])
            k = np.searchsorted(st_ut, res["utime"], side="right") - 1
            for seg, (fo, mo) in levels.items():
                fon = np.array([s["force_on"][s["segment_names"].index(seg)] if seg in s.get("segment_names", [])
                                else np.nan for s in self.status], dtype=float)
                mon = np.array([s["moment_on"][s["segment_names"].index(seg)] if seg in s.get("segment_names", [])
                                else np.nan for s in self.status], dtype=float)
                fo[k >= 0], mo[k >= 0] = fon[k[k >= 0]], mon[k[k >= 0]]
        return {"T": T, "log_ns": log.ts[idx] * 1000, "utime": res["utime"], "tick": res["tick"], "res": res,
                "joint_names": jn, "sensor_names": sn, "poses": poses, "local": local, "wrench": wrench,
                "levels": levels}

    def residual_dicts(self):
        """Every field of each kept residual message, as JSON-ready dicts."""
        res = self.frames["res"]
        T = self.frames["T"]
        cols = {}
        for name in msgs.residual_t.__slots__:
            v = res[name]
            if isinstance(v, np.ndarray) and len(v) == T:
                a = v.astype(bool) if msgs.residual_t.__typenames__[msgs.residual_t.__slots__.index(name)] == \
                    "boolean" else v
                if a.dtype.kind == "f" and not np.isfinite(a).all():
                    o = a.astype(object)
                    o[~np.isfinite(a)] = None       # JSON has no NaN
                    cols[name] = o.tolist()
                else:
                    cols[name] = a.tolist()
            else:
                cols[name] = [v] * T
        names = list(cols)
        for i in range(T):
            yield {n: cols[n][i] for n in names}

