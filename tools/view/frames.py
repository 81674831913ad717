"""contactd's LCM messages turned into what the view draws and the export
writes: plain dicts (every field of the message under its .lcm name, read
through the generated bindings' __slots__, so fields added to a message pass
through untouched), the segment wrenches, and a decimated copy of a log.
"""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))

import lcm  # noqa: E402
from contactd import contact_t, contacts_t, residual_t, status_t  # noqa: E402

FLAGS = sorted(((getattr(contact_t, k), k[5:].lower()) for k in dir(contact_t) if k.startswith("FLAG_")))
STATE_NAMES = {getattr(status_t, k): k[6:] for k in dir(status_t) if k.startswith("STATE_")}
TYPES = {"residual": residual_t, "contacts": contacts_t, "status": status_t}


LCM_SYNC = b"\xed\xa1\xda\x01"   # every event of an LCM log starts with it



def decode(cls, data):
    """The message of type cls in data, or None when data is not one. The
    generated decoders raise ValueError for another type's fingerprint, and
    struct.error (or worse) for a crafted or truncated datagram; a viewer
    skips those and counts them, it never dies of one."""
    try:
        return cls.decode(data)
    except Exception:   # noqa: BLE001 - any failure means "not a valid message"
        return None

def check_log(path):
    """None if PATH can be an LCM log, else why not (one line)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4)
    except OSError as e:
        return f"{path}: cannot read: {e.strerror}"
    if head != LCM_SYNC:
        return f"{path}: not an LCM log (it does not start with an LCM event)" if head else f"{path}: empty file"
    return None


def flag_names(bits):
    return [name for bit, name in FLAGS if bits & bit]


def _plain(v):
    if isinstance(v, float):
        return v if math.isfinite(v) else None     # JSON has no NaN
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, bytes):
        return list(v)
    if hasattr(v, "__slots__"):
        return to_dict(v)
    return v


def to_dict(msg):
    """Every field of an LCM message, by name; contact_t also gets flag_names."""
    d = {k: _plain(getattr(msg, k)) for k in msg.__slots__}
    if isinstance(msg, contact_t):
        d["flag_names"] = flag_names(msg.flags)
    return d


def segment_wrenches(res, segments):
    """{segment: [fx fy fz mx my mz]} in the base frame about the base origin:
    each sensor's residual minus those of the sensors directly below it (the
    isolation of docs/design.md; in one frame about one point the adjoints are
    the identity). Sensors missing from the message are skipped."""
    idx = {n: i for i, n in enumerate(res["sensor_names"])}
    out = {}
    for s in segments:
        i = idx.get(s["name"])
        if i is None:
            continue
        w = list(res["residual_base"][i])
        for c in s["children"]:
            if c in idx:
                w = [a - (b if b is not None else math.nan) if a is not None else None
                     for a, b in zip(w, res["residual_base"][idx[c]])]
        out[s["name"]] = [x if x is not None and math.isfinite(x) else None for x in w]
    return out


def residual_frame(res, t0, segments):
    """The part of a residual message the view needs at one instant."""
    return {"t": (res["utime"] - t0) * 1e-6, "utime": res["utime"], "tick": res["tick"], "state": res["state"],
            "q": res["q"], "joint_residual": res["joint_residual"], "joint_valid": res["joint_valid"],
            "residual_base": res["residual_base"], "sensor_valid": res["sensor_valid"],
            "sensor_age_us": res["sensor_age_us"], "segment_wrench": segment_wrenches(res, segments)}


def contact_keys(con):
    return tuple(sorted((k["segment"], k["onset_tick"]) for k in con["contacts"]))


class LogReader:
    """An LCM log decimated for the browser: residual frames on a grid of
    RATE Hz (the last message of each interval; the residuals' bandwidth is
    K/2pi, 8 Hz on the reference rig, so 100 Hz keeps their shape), contacts
    on the same grid plus every message at which the set of contacts changes
    (onsets and releases are never decimated away), and every status.
    At most MAX_FRAMES residual frames: a long log gets a coarser grid."""

    MAX_FRAMES = 30000

    def __init__(self, path, channels, segments, rate=100.0):
        self.path = path
        self.counts = {"residual": 0, "contacts": 0, "status": 0, "other": 0}
        raw = {"residual": [], "contacts": [], "status": []}
        by_channel = {channels[k]: k for k in raw}
        why = check_log(path)
        if why:
            raise IOError(why)
        try:
            log = lcm.EventLog(path, "r")
        except (IOError, OSError, ValueError) as e:
            raise IOError(f"{path}: cannot open as an LCM log: {e}")
        # Residuals are decoded only at the grid's rate (a log of 8 kHz
        # residuals would otherwise take seconds to open): they are binned by
        # the log's own event time (the logger's receive time, or the tick
        # time in a contactd --replay log), and only the kept ones decoded.
        res_kept = []
        for ev in log:
            kind = by_channel.get(ev.channel)
            if kind is None:
                self.counts["other"] += 1
                continue
            self.counts[kind] += 1
            if kind == "residual":
                res_kept.append((ev.timestamp, ev.data))
            else:
                raw[kind].append(ev.data)
        log.close()
        self.counts["bad"] = 0

        def all_of(cls, datas):
            out = []
            for d in datas:
                msg = decode(cls, d)
                if msg is None:
                    self.counts["bad"] += 1
                else:
                    out.append(to_dict(msg))
            return out
        cons = all_of(contacts_t, raw["contacts"])
        stas = all_of(status_t, raw["status"])
        span = (res_kept[-1][0] - res_kept[0][0]) * 1e-6 if res_kept else 0.0
        if span * rate > self.MAX_FRAMES:
            rate = self.MAX_FRAMES / span
        self.rate = rate
        step = 1e6 / rate
        e0 = res_kept[0][0] if res_kept else 0
        picked = [data for i, (et, data) in enumerate(res_kept)
                  if i == 0 or i + 1 == len(res_kept) or (res_kept[i + 1][0] - e0) // step != (et - e0) // step]
        decoded = all_of(residual_t, picked)
        t0 = decoded[0]["utime"] if decoded else min([m["utime"] for m in cons + stas] or [0])
        self.t0 = t0
        self.duration = (decoded[-1]["utime"] - t0) * 1e-6 if decoded else 0.0
        frames = [residual_frame(r, t0, segments) for r in decoded]
        if frames:    # the names, once (every message of one daemon run carries the same)
            frames[0]["joint_names"], frames[0]["sensor_names"] = decoded[0]["joint_names"], decoded[0]["sensor_names"]
        self.frames = frames
        kept, prev_keys = [], None
        for i, m in enumerate(cons):
            keys = contact_keys(m)
            b = math.floor((m["utime"] - t0) / step)
            nxt = math.floor((cons[i + 1]["utime"] - t0) / step) if i + 1 < len(cons) else None
            if keys != prev_keys or nxt != b:
                m["t"] = (m["utime"] - t0) * 1e-6
                kept.append(m)
            prev_keys = keys
        self.contacts = kept
        for m in stas:
            m["t"] = (m["utime"] - t0) * 1e-6
        self.status = stas

    def document(self):
        return {"path": self.path, "counts": self.counts, "duration": self.duration, "rate": self.rate,
                "t0_utime": self.t0, "frames": self.frames, "contacts": self.contacts, "status": self.status}
