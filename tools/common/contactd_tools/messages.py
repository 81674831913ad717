"""contactd's LCM messages for the tools: plain dicts (every field under its
.lcm name, through the generated bindings' __slots__, so a field added to a
message passes through untouched), columns of many messages at once (a
message whose layout is fixed within a run, residual_t, is read straight
into numpy arrays), and the segment wrenches.
"""
import math
import os
import sys

import numpy as np

from . import REPO

sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))
from contactd import contact_t, contacts_t, event_t, residual_t, status_t  # noqa: E402

try:
    from contactd import ack_t  # noqa: E402
except ImportError:      # pragma: no cover - older generated types
    ack_t = None

FLAGS = sorted(((getattr(contact_t, k), k[5:].lower()) for k in dir(contact_t) if k.startswith("FLAG_")))
STATE_NAMES = {getattr(status_t, k): k[6:] for k in dir(status_t) if k.startswith("STATE_")}
EVENT_KINDS = {getattr(event_t, k): k[5:].lower() for k in dir(event_t) if k.startswith("KIND_")}
TYPES = {"residual": residual_t, "contacts": contacts_t, "status": status_t, "events": event_t}
# The flags a user must see: the point is missing or uncertain, or the link is in doubt.
WARN_FLAGS = ("grazing", "not_pure_force", "line_misses", "no_force", "link_mismatch", "no_geometry",
              "partial_wrench")


def decode(cls, data):
    """The cls in data, or None when data is not one. The generated
    decoders raise ValueError for another type's fingerprint, and
    struct.error (or worse) for a crafted or truncated message; a message
    that does not encode back to the same bytes (bytes beyond it, a
    boolean that is neither 0 nor 1) is not taken either. A tool skips
    those and counts them, it never dies of one."""
    data = bytes(data)
    try:
        m = cls.decode(data)
        return m if m.encode() == data else None
    except Exception:   # noqa: BLE001 - any failure means "not a valid message"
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


# ---- columns

_SIZES = {"int8_t": ("i1", 1), "boolean": ("u1", 1), "byte": ("u1", 1), "int16_t": (">i2", 2),
          "int32_t": (">i4", 4), "int64_t": (">i8", 8), "float": (">f4", 4), "double": (">f8", 8)}


def layout(msg):
    """The numpy dtype of msg's encoding (fingerprint first), for messages
    of primitive and string fields: strings become opaque bytes of the
    length they have in msg (within one run of the daemon the names do not
    change). None for a type with nested messages."""
    fields, off = [("_fp", ">u8", ())], 8
    cls = type(msg)
    for name, typ, dims in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
        shape = tuple(d if isinstance(d, int) else getattr(msg, d) for d in (dims or []))
        if typ == "string":
            vals = getattr(msg, name)
            flat = list(np.array(vals, dtype=object).ravel()) if shape else [vals]
            size = sum(4 + len(s.encode()) + 1 for s in flat)
            fields.append((name, f"V{size}", ()))
            off += size
        elif typ in _SIZES:
            dt, sz = _SIZES[typ]
            fields.append((name, dt, shape))
            off += sz * int(np.prod(shape, dtype=np.int64)) if shape else sz
        else:
            return None
    return np.dtype([(n, t, s) for n, t, s in fields]), off


def columns(log, idx, cls):
    """Fields of the cls messages at event indices idx of log, as numpy
    arrays (one row per message; string fields: the first message's values,
    and rows whose strings differ are left out), plus "_index" (the event
    indices kept) and "_bad" (indices that did not decode)."""
    idx = np.asarray(idx)
    out_rows, bad, first = [], [], None
    if len(idx) == 0:
        return {"_index": idx, "_bad": idx}
    sizes = log.size[idx]
    parts = []
    for size in np.unique(sizes):
        sel = idx[sizes == size]
        msg = decode(cls, log.data(sel[0]))
        lay = layout(msg) if msg is not None else None
        if lay is None or lay[1] != size:
            bad.extend(sel.tolist())
            continue
        dt, L = lay
        rows = log.buf[log.off[sel, None] + np.arange(L)].copy().view(dt)[:, 0]
        # the strings of every row as in the first: one daemon run
        same = np.ones(len(sel), bool)
        for name in dt.names:
            if dt[name].kind == "V" and dt[name].shape == ():
                same &= rows[name] == rows[name][0]
        bad.extend(sel[~same].tolist())
        parts.append((sel[same], rows[same], msg))
        if first is None:
            first = msg
    if not parts:
        return {"_index": idx[:0], "_bad": np.array(sorted(bad), dtype=np.int64)}
    # One run's layout (the largest group) is what the tools draw.
    sel, rows, msg = max(parts, key=lambda p: len(p[0]))
    for s, _, _ in parts:
        if s is not sel:
            bad.extend(s.tolist())
    order = np.argsort(sel, kind="stable")
    sel, rows = sel[order], rows[order]
    out = {"_index": sel, "_bad": np.array(sorted(bad), dtype=np.int64)}
    for name in rows.dtype.names:
        if name == "_fp":
            continue
        if rows.dtype[name].kind == "V" and rows.dtype[name].shape == ():
            out[name] = getattr(msg, name)
        else:
            a = rows[name]
            out[name] = a.astype(a.dtype.newbyteorder("=")) if a.dtype.byteorder == ">" else a
    return out


# ---- segment wrenches

def segment_wrench_columns(res, segments):
    """{segment: T x 6 array} of the external wrench on each segment, base
    frame, moment about the base origin: its sensor's residual minus those of
    the sensors directly below it. In one frame about one point the adjoints
    are the identity, so the isolation is a subtraction. res: columns of
    residual_t; NaN where a sensor is invalid."""
    names = list(res["sensor_names"])
    W = np.array(res["residual_base"], dtype=float)        # T x ns x 6
    valid = np.array(res["sensor_valid"], dtype=bool)
    out = {}
    for s in segments:
        if s["name"] not in names:
            continue
        i = names.index(s["name"])
        w = W[:, i, :].copy()
        ok = valid[:, i].copy()
        for c in s["children"]:
            if c in names:
                j = names.index(c)
                w -= W[:, j, :]
                ok &= valid[:, j]
        w[~ok] = np.nan
        out[s["name"]] = w
    return out


def at_point(w, p):
    """A wrench (force, moment about the base origin) with its moment about
    the point p instead: m_p = m_0 − p × f. Arrays of T rows work too."""
    w = np.asarray(w, dtype=float)
    f, m = w[..., :3], w[..., 3:]
    return np.concatenate([f, m - np.cross(p, f)], axis=-1)


def contacts_to_keep(log, ci, step):
    """Of the contacts_t events ci of log, those to decode: every message at
    which the set of contacts may change, found without decoding the others
    (the set changes only with an event, which moves events_seq, an int64
    at byte 33 after the fingerprint, utime, tick, seq and state; or with
    the message's length), and the first of each grid interval of step µs
    of log time while a contact is on (a message longer than the shortest).
    step 0: all of them."""
    ci = np.asarray(ci)
    if not len(ci) or not step:
        return ci
    ok = log.size[ci] >= 41
    es = np.full(len(ci), -1, np.int64)
    okc = ci[ok]
    es[ok] = log.buf[log.off[okc, None] + 33 + np.arange(8)].copy().view(">i8")[:, 0]
    size = log.size[ci]
    change = np.ones(len(ci), bool)
    change[1:] = (es[1:] != es[:-1]) | (size[1:] != size[:-1])
    active = size > size.min()
    b = (log.ts[ci] - log.ts[ci[0]]) // step
    first = np.ones(len(ci), bool)
    first[1:] = b[1:] != b[:-1]
    return ci[change | (active & first)]


def contact_keys(con):
    """The identity of a contacts message's set of contacts."""
    return tuple(sorted((k["segment"], k["onset_tick"]) for k in con["contacts"]))
