"""contactd-export's Rerun recording (.rrd), written with the Rerun SDK
(PyPI rerun-sdk):

  robot/...                    the description as a URDF (its visual meshes, else
                               its collision shapes), through Rerun's URDF loader
  transforms/<joint>           each movable joint's transform at q (frames named
                               after the links, as the URDF loader names them)
  contacts/<segment>           the contact point, its force as an arrow pointing at
                               it and a label, in the segment's colour
  wrenches/<segment>           the segment's force (and moment) at its sensor
  residuals/joints/<joint>     joint residuals, N·m (scalars)
  segments/<segment>/...       |f|, |m| at the sensor and the detection levels (scalars)
  events                       onsets, releases, state transitions (text log)
  health                       each change of state or cause (text log)

Timelines: log_time (when the record was logged) and tick_time (the
tick's utime), both as timestamps.
"""
import math
import os
import tempfile

import numpy as np

from contactd_tools import colors
from contactd_tools import messages as msgs

FORCE_SCALE = 0.01      # m per N, as in contactd-view
MOMENT_SCALE = 0.1


class RerunMissing(Exception):
    pass


def _rgb(hexstr, k=1.0):
    return [int(round(c * 255 * k)) for c in colors.rgb(hexstr)]


def write(path, sel, model):
    try:
        import rerun as rr
        from rerun.urdf import UrdfTree
    except ImportError as e:
        raise RerunMissing(f"--rrd needs the Rerun SDK (PyPI rerun-sdk; scripts/install-deps.sh installs it): {e}")
    F = sel.frames
    rec = rr.RecordingStream("contactd", recording_id=os.path.basename(path))
    rec.save(path)

    def times(log_ns, ut):
        return [rr.TimeColumn("log_time", timestamp=np.asarray(log_ns, dtype="datetime64[ns]")),
                rr.TimeColumn("tick_time", timestamp=(np.asarray(ut, dtype=np.int64) * 1000).astype("datetime64[ns]"))]

    def at(log_ns, ut):
        rec.set_time("log_time", timestamp=np.datetime64(int(log_ns), "ns"))
        rec.set_time("tick_time", timestamp=np.datetime64(int(ut) * 1000, "ns"))

    # the robot: the description as a URDF file, meshes by their resolved paths
    with tempfile.TemporaryDirectory(prefix="contactd-export-") as tmp:
        urdf = os.path.join(tmp, f"{model.robot}.urdf")
        with open(urdf, "w") as fh:
            fh.write(model.urdf_text(tint_links=False))
        tree = UrdfTree.from_file_path(urdf, entity_path_prefix="robot")
        tree.log_urdf_to_recording(rec)
        idx = times(F["log_ns"], F["utime"])
        qv = model.joint_values({n: F["res"]["q"][:, j] for j, n in enumerate(F["joint_names"])})
        for joint in tree.joints():
            if joint.joint_type not in ("revolute", "continuous", "prismatic"):
                continue
            v = np.broadcast_to(np.asarray(qv.get(joint.name, 0.0), dtype=float), (F["T"],))
            rec.send_columns(f"transforms/{joint.name}", indexes=idx,
                             columns=joint.compute_transform_columns(v.tolist(), clamp=False))
    # contacts and wrenches are in the base frame: the root link's
    for ent in ["contacts/" + s["name"] for s in model.segments] + ["wrenches/" + s["name"] for s in model.segments]:
        rec.log(ent, rr.CoordinateFrame(model.root), static=True)
    # residuals and segment wrenches as scalars, in columns
    jr = np.asarray(F["res"]["joint_residual"], dtype=float)
    for j, n in enumerate(F["joint_names"]):
        rec.send_columns(f"residuals/joints/{n}", indexes=idx, columns=rr.Scalars.columns(scalars=jr[:, j]))
    for s in model.segments:
        w = F["wrench"].get(s["name"])
        if w is None:
            continue
        fo, mo = F["levels"][s["name"]]
        for key, vals in (("force_norm", np.linalg.norm(w[:, :3], axis=1)), ("force_on", fo),
                          ("moment_norm", np.linalg.norm(w[:, 3:], axis=1)), ("moment_on", mo)):
            rec.send_columns(f"segments/{s['name']}/{key}", indexes=idx, columns=rr.Scalars.columns(scalars=vals))
        rec.log(f"segments/{s['name']}/force_norm", rr.SeriesLines(colors=[_rgb(s["color"])], names=["|f| N"]),
                static=True)
        rec.log(f"segments/{s['name']}/force_on", rr.SeriesLines(colors=[_rgb(s["color"], 0.6)], names=["force_on N"]),
                static=True)
    # wrench arrows at the sensors, every frame
    poses = F["poses"]
    for s in model.segments:
        w = F["wrench"].get(s["name"])
        if w is None:
            continue
        p = poses[s["link"]][1]
        col = _rgb(s["color"], 0.6)
        for i in range(F["T"]):
            at(F["log_ns"][i], F["utime"][i])
            f, m = w[i, :3], w[i, 3:]
            if not np.isfinite(w[i]).all() or np.linalg.norm(f) < 1.0:
                rec.log(f"wrenches/{s['name']}", rr.Clear(recursive=False))
                continue
            vec = [f * FORCE_SCALE] + ([m * MOMENT_SCALE] if np.linalg.norm(m) * MOMENT_SCALE > 0.02 else [])
            rec.log(f"wrenches/{s['name']}", rr.Arrows3D(origins=[p[i]] * len(vec), vectors=vec,
                                                          colors=[col] * len(vec), radii=0.004))
    # contacts
    live = set()
    for c in sel.contacts:
        at(c["log_ns"], c["utime"])
        now = set()
        for k in c["contacts"]:
            seg = k["segment"]
            now.add(seg)
            col = _rgb(model.colors.get(seg, colors.NO_SEGMENT))
            f = np.array([x if x is not None else np.nan for x in k["force_base"]], dtype=float)
            fn = float(np.linalg.norm(f))
            label = f"{seg}{' · ' + k['link'] if k['link'] else ''} · {fn:.1f} N"
            if "localized" in k["flag_names"] and fn > 0:
                p = np.array(k["point_base"], dtype=float)
                length = min(max(fn * FORCE_SCALE, 0.05), 0.4)
                rec.log(f"contacts/{seg}", rr.Points3D([p], colors=[col], radii=0.018, labels=[label]),
                        rr.Arrows3D(origins=[p - f / fn * length], vectors=[f / fn * length], colors=[col],
                                    radii=0.005))
            else:
                rec.log(f"contacts/{seg}", rr.Clear(recursive=False))
        for seg in live - now:
            rec.log(f"contacts/{seg}", rr.Clear(recursive=False))
        live = now
    # events and health
    st = msgs.STATE_NAMES
    for e in sel.events:
        at(e["log_ns"], e["utime"])
        if e["kind_name"] == "transition":
            to = st.get(e["to_state"], str(e["to_state"]))
            text = f"{st.get(e['from_state'], e['from_state'])} -> {to}" + (f": {e['cause']}" if e["cause"] else "")
            level = "ERROR" if to == "FAULT" else "WARN" if to == "DEGRADED" else "INFO"
            color = None
        else:
            f = [x if x is not None else float("nan") for x in e["force_base"]]
            text = f"{e['kind_name'].replace('_', ' ')} on {e['segment']}" + \
                   (f" ({e['link']})" if e["link"] else "") + f", |f| {math.sqrt(sum(x * x for x in f)):.1f} N"
            level = "WARN" if e["kind_name"] != "contact_release" else "INFO"
            color = _rgb(model.colors.get(e["segment"], colors.NO_SEGMENT))
        rec.log("events", rr.TextLog(text, level=level, color=color))
    prev = None
    for s in sel.status:
        key = (s["state"], s["cause"])
        if key != prev:
            at(s["log_ns"], s["utime"])
            level = "ERROR" if s["state_name"] == "FAULT" else "WARN" if s["state_name"] != "RUNNING" else "INFO"
            rec.log("health", rr.TextLog(s["state_name"] + (f": {s['cause']}" if s["cause"] else ""), level=level))
        prev = key
    rec.flush()
    rec.disconnect()
    return f"{path}: {os.path.getsize(path) / 1e6:.1f} MB"
