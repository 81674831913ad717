"""contactd-export's MCAP: Foxglove's own schemas (protobuf, from
foxglove-schemas-protobuf) where one exists, strict JSON schemas for
contactd's messages. docs/tools.md lists the topics.

Times: log_time is when the record was logged (the logger's receive time;
in a `contactd --replay --lcm-log` log, the tick's time), publish_time and
every timestamp inside a message the tick's time (utime). Each channel
numbers its messages (sequence 1, 2, ...); each schema is written once.
"""
import base64
import json
import math
import os

import numpy as np
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set
from foxglove_schemas_protobuf.ArrowPrimitive_pb2 import ArrowPrimitive
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3

from contactd_tools import colors
from contactd_tools import messages as msgs
from contactd_tools import model as cdmodel
import pbwire

FORCE_SCALE = 0.01      # m per N, as in contactd-view
MOMENT_SCALE = 0.1      # m per N·m
WRENCH_MIN_N = 1.0
MEDIA = {".dae": "model/vnd.collada+xml", ".stl": "model/stl", ".obj": "model/obj", ".glb": "model/gltf-binary"}


# ---- strict JSON schemas of contactd's messages

_JSON_TYPES = {"int8_t": "integer", "int16_t": "integer", "int32_t": "integer", "int64_t": "integer",
               "byte": "integer", "float": "number", "double": "number", "string": "string", "boolean": "boolean"}


def lcm_json_schema(cls, extra=None):
    """A JSON schema of an LCM type from its generated binding (names, types,
    dimensions): every field required, nothing else allowed; floats may be
    null (JSON has no NaN)."""
    props = {}
    for name, typ, dims in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
        if typ in _JSON_TYPES:
            s = {"type": [_JSON_TYPES[typ], "null"] if _JSON_TYPES[typ] == "number" else _JSON_TYPES[typ]}
        else:
            sub = getattr(msgs, typ.rpartition(".")[2])
            s = lcm_json_schema(sub, {"flag_names": {"type": "array", "items": {"type": "string"}}}
                                if sub is msgs.contact_t else None)
        for d in reversed(dims or []):
            s = {"type": "array", "items": s}
            if isinstance(d, int):
                s.update(minItems=d, maxItems=d)
        props[name] = s
    props.update(extra or {})
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "contactd." + cls.__name__,
            "type": "object", "properties": props, "required": list(props), "additionalProperties": False}


def _strict(props, title, description=""):
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": title, "description": description,
            "type": "object", "properties": props, "required": list(props), "additionalProperties": False}


NUM = {"type": ["number", "null"]}
VEC3 = _strict({k: NUM for k in "xyz"}, "vector")
STAMP = _strict({"sec": {"type": "integer"}, "nsec": {"type": "integer"}}, "time")
SEGMENT_WRENCH_SCHEMA = _strict({
    "timestamp": STAMP, "segment": {"type": "string"}, "sensor_frame": {"type": "string"},
    "valid": {"type": "boolean"}, "force": VEC3, "torque": VEC3, "force_norm": NUM, "torque_norm": NUM,
    "force_on": NUM, "moment_on": NUM}, "contactd.SegmentWrench",
    "External wrench on one segment (its sensor's residual minus those of the sensors directly below), base "
    "frame axes, N and N·m, torque about the segment's sensor origin; force_on and moment_on: the detection "
    "levels then in force (status_t)")
STRING_SCHEMA = _strict({"data": {"type": "string"}}, "std_msgs/String")


_WRENCH_FMT = ('{"timestamp":{"sec":%d,"nsec":%d},"segment":%s,"sensor_frame":%s,"valid":true,'
               '"force":{"x":%r,"y":%r,"z":%r},"torque":{"x":%r,"y":%r,"z":%r},"force_norm":%r,"torque_norm":%r,'
               '"force_on":%s,"moment_on":%s}')


def vec(v):
    return {"x": _num(v[0]), "y": _num(v[1]), "z": _num(v[2])}


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


# ---- the writer

class Out:
    def __init__(self, path):
        self.fh = open(path, "wb")
        self.w = Writer(self.fh, compression=CompressionType.ZSTD, chunk_size=4 * 1024 * 1024)
        self.w.start(profile="", library="contactd-export")
        self.schemas, self.channels, self.seq, self.counts = {}, {}, {}, {}
        self.pending = []

    def schema(self, name, encoding, data):
        if name not in self.schemas:
            self.schemas[name] = self.w.register_schema(name=name, encoding=encoding, data=data)
        return self.schemas[name]

    def channel(self, topic, proto=None, json_schema=None):
        if topic not in self.channels:
            if proto is not None:
                name = proto.DESCRIPTOR.full_name
                sid = self.schema(name, "protobuf", build_file_descriptor_set(proto).SerializeToString())
                enc = "protobuf"
            else:
                sid = self.schema(json_schema["title"], "jsonschema", json.dumps(json_schema).encode())
                enc = "json"
            self.channels[topic] = self.w.register_channel(topic=topic, message_encoding=enc, schema_id=sid)
            self.seq[topic] = 0
        return self.channels[topic]

    def add(self, topic, data, log_ns, pub_ns, proto=None, json_schema=None):
        """Queues a message; finish() writes them all in log-time order."""
        ch = self.channel(topic, proto, json_schema)
        self.pending.append((int(log_ns), len(self.pending), ch, topic, int(pub_ns), data))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def finish(self):
        """Every message in log-time order (a reader reading the file in
        order meets them as they were logged), each channel numbered 1, 2, ..."""
        self.pending.sort()
        add = self.w.add_message
        seq = self.seq
        for log_ns, _, ch, topic, pub_ns, data in self.pending:
            seq[topic] += 1
            add(channel_id=ch, log_time=log_ns, publish_time=pub_ns, data=data, sequence=seq[topic])
        self.pending = []

    def json(self, topic, schema, obj, log_ns, pub_ns):
        self.add(topic, json.dumps(obj, separators=(",", ":"), allow_nan=False).encode(), log_ns, pub_ns,
                 json_schema=schema)


def color(hexstr, a=1.0, k=1.0):
    r, g, b = colors.rgb(hexstr)
    return Color(r=r * k, g=g * k, b=b * k, a=a)


def pose(p, R=None):
    x, y, z, w = cdmodel.quaternion(R) if R is not None else (0.0, 0.0, 0.0, 1.0)
    return Pose(position=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=Quaternion(x=x, y=y, z=z, w=w))


def along(d):
    """A rotation taking +x (a Foxglove arrow's axis) onto the unit vector d."""
    d = np.asarray(d, dtype=float)
    c = float(d[0])
    if c < -1 + 1e-12:
        return np.diag([-1.0, 1.0, -1.0])   # half a turn about y
    v = np.array([0.0, -d[2], d[1]])          # x × d
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def arrow(origin, vec_, length, col, diameter):
    n = float(np.linalg.norm(vec_))
    head = min(0.05, 0.35 * length)
    return ArrowPrimitive(pose=pose(origin, along(np.asarray(vec_) / n)), shaft_length=max(length - head, 1e-4),
                          shaft_diameter=diameter, head_length=head, head_diameter=diameter * 2.6, color=col)


def stamp(ts, ns):
    ts.FromNanoseconds(int(ns))


def data_uri(path):
    media = MEDIA.get(os.path.splitext(path)[1].lower(), "application/octet-stream")
    with open(path, "rb") as fh:
        return f"data:{media};base64," + base64.b64encode(fh.read()).decode()


def robot_scene(model, ns):
    """The collision shapes, each link's in its segment's tint, locked to the
    link frames: the optional layer beside the URDF's visuals."""
    msg = SceneUpdate()
    for name, ln in model.links.items():
        shapes = [s for s in ln.get("shapes", []) if s["kind"] != "mesh"]
        if not shapes:
            continue
        seg = model.link_segment.get(name)
        col = color(colors.tint(model.colors[seg]) if seg else colors.NO_SEGMENT)
        e = msg.entities.add(frame_id=name, id="collision/" + name, frame_locked=True)
        stamp(e.timestamp, ns)
        for s in shapes:
            P = pose(s["xyz"], np.array(s["R"]).reshape(3, 3))
            if s["kind"] == "sphere":
                d = 2 * s["radius"]
                e.spheres.add(pose=P, size=Vector3(x=d, y=d, z=d), color=col)
            elif s["kind"] in ("cylinder", "capsule"):
                d = 2 * s["radius"]
                e.cylinders.add(pose=P, size=Vector3(x=d, y=d, z=s["length"]), bottom_scale=1, top_scale=1,
                                color=col)
            elif s["kind"] == "box":
                e.cubes.add(pose=P, size=Vector3(x=s["size"][0], y=s["size"][1], z=s["size"][2]), color=col)
    return msg


def contacts_scene(con, model):
    msg = SceneUpdate()
    ns = con["utime"] * 1000
    d = msg.deletions.add(type=SceneEntityDeletion.Type.ALL)
    stamp(d.timestamp, ns)
    root = model.root
    for k in con["contacts"]:
        hexc = model.colors.get(k["segment"], colors.NO_SEGMENT)
        col = color(hexc)
        e = msg.entities.add(frame_id=root, id=f"contact/{k['segment']}/{k['onset_tick']}")
        stamp(e.timestamp, ns)
        f = np.array([x if x is not None else np.nan for x in k["force_base"]], dtype=float)
        fn = float(np.linalg.norm(f))
        fl = set(k["flag_names"])
        tag = None
        if "localized" in fl:
            p = np.array(k["point_base"], dtype=float)
            e.spheres.add(pose=pose(p), size=Vector3(x=0.036, y=0.036, z=0.036), color=col)
            if "grazing" in fl:
                e.spheres.add(pose=pose(p), size=Vector3(x=0.064, y=0.064, z=0.064), color=color(hexc, 0.3))
            if fn > 0:
                length = min(max(fn * FORCE_SCALE, 0.05), 0.4)
                tail = p - f / fn * length
                e.arrows.append(arrow(tail, f, length, col, 0.01))
                tag = tail
            else:
                tag = p
        elif fn > 0:
            m = np.array(k["moment_base"], dtype=float)
            x = np.cross(f, m) / fn ** 2
            u = f / fn
            e.lines.add(type=LinePrimitive.Type.LINE_STRIP, pose=pose([0, 0, 0]), thickness=0.004,
                        points=[Point3(x=float(a), y=float(b), z=float(c)) for a, b, c in (x - 0.4 * u, x + 0.4 * u)],
                        color=col)
            tag = x - 0.4 * u
        if tag is not None:
            warn = [n.replace("_", " ") for n in k["flag_names"] if n in msgs.WARN_FLAGS]
            text = f"{k['segment']}{' · ' + k['link'] if k['link'] else ''} · {fn:.1f} N" + \
                   (" · " + ", ".join(warn) if warn else "")
            e.texts.add(pose=pose(tag), billboard=True, font_size=14, scale_invariant=True, color=col, text=text)
    return msg


LEVEL = {"INFO": Log.Level.INFO, "WARNING": Log.Level.WARNING, "ERROR": Log.Level.ERROR}


def event_log(e):
    """An event as foxglove.Log: onsets warn, releases inform, transitions
    by the state entered."""
    st = msgs.STATE_NAMES
    kind = e["kind_name"]
    if kind == "transition":
        to = st.get(e["to_state"], str(e["to_state"]))
        lvl = "ERROR" if to == "FAULT" else "WARNING" if to == "DEGRADED" else "INFO"
        text = f"{st.get(e['from_state'], e['from_state'])} -> {to}" + (f": {e['cause']}" if e["cause"] else "")
    else:
        f = [x if x is not None else float("nan") for x in e["force_base"]]
        lvl = "WARNING" if kind in ("contact_onset", "contact_suspended") else "INFO"
        text = f"{kind.replace('_', ' ')} on {e['segment']}" + (f" ({e['link']})" if e["link"] else "") + \
               f", |f| {math.sqrt(sum(x * x for x in f)):.1f} N" + \
               (f", flags {' '.join(e['flag_names'])}" if e["flag_names"] else "")
    m = Log(level=LEVEL[lvl], message=text, name="contactd/events", file="", line=0)
    stamp(m.timestamp, e["utime"] * 1000)
    return m


def write(path, sel, model, meshes=True):
    """Writes the MCAP; returns a phrase for the summary line."""
    out = Out(path)
    F = sel.frames
    ns0, pub0 = int(F["log_ns"][0]), int(F["utime"][0]) * 1000
    # the robot, once at the start (Foxglove keeps the newest of a topic when seeking)
    files = {}

    def mesh(f):
        if not meshes or not f:
            return None
        if f not in files:
            files[f] = data_uri(f)
        return files[f]
    urdf = model.urdf_text(mesh_uri=lambda v: mesh(v.get("file")), collision_uri=lambda s: mesh(s.get("file")))
    out.json("/robot_description", STRING_SCHEMA, {"data": urdf}, ns0, pub0)
    out.add("/robot", robot_scene(model, pub0).SerializeToString(), ns0, pub0, proto=SceneUpdate)
    # transforms and wrenches, every frame
    tree = pbwire.TransformTree([(j.parent, j.child) for j, _, _ in F["local"]])
    trans = [t.tolist() for _, t, _ in F["local"]]
    quats = [q.tolist() for _, _, q in F["local"]]
    segs = [s for s in model.segments if s["name"] in F["wrench"]]
    wl = {s["name"]: F["wrench"][s["name"]].tolist() for s in segs}
    at = {s["name"]: F["poses"][s["link"]][1].tolist() for s in segs}
    valid = np.asarray(F["res"]["sensor_valid"], dtype=bool)
    sidx = {n: i for i, n in enumerate(F["sensor_names"])}
    lv = {n: (F["levels"][n][0].tolist(), F["levels"][n][1].tolist()) for n in wl}
    wcol = {s["name"]: tuple(c * 0.6 for c in colors.rgb(s["color"])) + (0.9,) for s in segs}
    jname = {s["name"]: json.dumps(s["name"]) for s in segs}
    jlink = {s["name"]: json.dumps(s["link"]) for s in segs}
    for i, (lns, ut) in enumerate(zip(F["log_ns"].tolist(), F["utime"].tolist())):
        pns = ut * 1000
        out.add("/tf", tree.encode(pns, [t[i] for t in trans], [q[i] for q in quats]), lns, pns,
                proto=FrameTransforms)
        parts = [pbwire.delete_all(pns)]
        for s in segs:
            name = s["name"]
            w = wl[name][i]
            p = at[name][i]
            ok = bool(valid[i, sidx[name]]) and all(math.isfinite(x) for x in w)
            fn = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2) if ok else None
            mn = math.sqrt(w[3] ** 2 + w[4] ** 2 + w[5] ** 2) if ok else None
            fo, mo = lv[name][0][i], lv[name][1][i]
            if ok:      # the common case, formatted directly (as json would: repr of each float)
                data = _WRENCH_FMT % (ut // 1000000, (ut % 1000000) * 1000, jname[name], jlink[name], *w, fn, mn,
                                      repr(fo) if math.isfinite(fo) else "null",
                                      repr(mo) if math.isfinite(mo) else "null")
                out.add(f"/contactd/wrench/{name}", data.encode(), lns, pns, json_schema=SEGMENT_WRENCH_SCHEMA)
            else:
                out.json(f"/contactd/wrench/{name}", SEGMENT_WRENCH_SCHEMA, {
                    "timestamp": {"sec": ut // 1000000, "nsec": (ut % 1000000) * 1000}, "segment": name,
                    "sensor_frame": s["link"], "valid": ok, "force": vec(w[:3]), "torque": vec(w[3:]),
                    "force_norm": fn, "torque_norm": mn, "force_on": _num(fo), "moment_on": _num(mo)}, lns, pns)
            if not ok or fn < WRENCH_MIN_N:
                continue
            arrows = [_arrow_wire(p, w[:3], fn, min(fn * FORCE_SCALE, 0.5), wcol[name], 0.014)]
            if mn * MOMENT_SCALE > 0.02:
                arrows.append(_arrow_wire(p, w[3:], mn, min(mn * MOMENT_SCALE, 0.4), wcol[name], 0.006))
            parts.append(pbwire.entity(pns, model.root, f"wrench/{name}", arrows))
        out.add("/wrenches", b"".join(parts), lns, pns, proto=SceneUpdate)
    rs = lcm_json_schema(msgs.residual_t)
    for lns, ut, d in zip(F["log_ns"].tolist(), F["utime"].tolist(), sel.residual_dicts()):
        out.json("/contactd/residual", rs, d, lns, ut * 1000)
    cs = lcm_json_schema(msgs.contacts_t)
    for c in sel.contacts:
        out.add("/contacts", contacts_scene(c, model).SerializeToString(), c["log_ns"], c["utime"] * 1000,
                proto=SceneUpdate)
        out.json("/contactd/contacts", cs, _clean(c, ("log_ns", "changed", "t")), c["log_ns"], c["utime"] * 1000)
    ss = lcm_json_schema(msgs.status_t)
    prev = None
    for s in sel.status:
        out.json("/contactd/status", ss, _clean(s, ("log_ns", "t")), s["log_ns"], s["utime"] * 1000)
        key = (s["state"], s["cause"])
        if key != prev:     # the health as a log line: each change of state or cause
            lvl = "ERROR" if s["state_name"] == "FAULT" else "WARNING" if s["state_name"] != "RUNNING" else "INFO"
            m = Log(level=LEVEL[lvl], message=s["state_name"] + (f": {s['cause']}" if s["cause"] else ""),
                    name="contactd/health", file="", line=0)
            stamp(m.timestamp, s["utime"] * 1000)
            out.add("/health", m.SerializeToString(), s["log_ns"], s["utime"] * 1000, proto=Log)
        prev = key
    es = lcm_json_schema(msgs.event_t, {"kind_name": {"type": "string"},
                                        "flag_names": {"type": "array", "items": {"type": "string"}}})
    for e in sel.events:
        out.add("/events", event_log(e).SerializeToString(), e["log_ns"], e["utime"] * 1000, proto=Log)
        out.json("/contactd/events", es, _clean(e, ("log_ns", "t")), e["log_ns"], e["utime"] * 1000)
    out.finish()
    out.w.add_attachment(create_time=0, log_time=ns0, name="robot.urdf", media_type="application/xml",
                         data=urdf.encode())
    out.w.add_metadata("contactd", {
        "config": os.path.basename(str(model.config)), "robot": model.robot, "base_frame": model.root,
        "segments": ",".join(s["name"] for s in model.segments),
        "segment_colors": json.dumps(model.colors), "layout": os.path.basename(layout_path(path))})
    out.w.finish()
    out.fh.close()
    with open(layout_path(path), "w") as fh:
        json.dump(layout(model), fh, indent=1)
        fh.write("\n")
    n = sum(out.counts.values())
    return f"{path}: {n} messages on {len(out.counts)} topics, {os.path.getsize(path) / 1e6:.1f} MB, layout " \
           f"{os.path.basename(layout_path(path))}"


def layout(model):
    """A Foxglove (and Lichtblick) layout for this model's export: the 3D
    view (the URDF's visuals, the contacts and the segment wrenches; the
    tinted collision shapes as a layer to switch on), the joint residuals,
    each segment's |f| and |m| at its sensor against its detection levels,
    and the events and health as log panels."""
    plot = lambda title, paths, ylabel: {   # noqa: E731
        "paths": [{"value": v, "enabled": True, "timestampMethod": "receiveTime", "label": lab,
                   **({"color": c} if c else {})} for v, lab, c in paths],
        "showLegend": True, "legendDisplay": "top", "showPlotValuesInLegend": False, "showXAxisLabels": True,
        "showYAxisLabels": True, "isSynced": True, "xAxisVal": "timestamp", "sidebarDimension": 240,
        "yAxisLabel": ylabel, "foxglovePanelTitle": title}
    cfg = {
        "3D!contactd": {
            "followTf": model.root, "followMode": "follow-pose",
            "cameraState": {"perspective": True, "distance": 2.6, "phi": 60, "thetaOffset": 30,
                            "targetOffset": [0.25, 0, 0.4], "target": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                            "fovy": 45, "near": 0.01, "far": 100},
            "scene": {"transforms": {"showLabel": False, "axisScale": 0.3}},
            "transforms": {}, "layers": {},
            "topics": {"/robot_description": {"visible": True, "displayMode": "auto"},
                       "/robot": {"visible": False}, "/contacts": {"visible": True},
                       "/wrenches": {"visible": True}},
        },
        "Plot!joints": plot("joint residuals", [(f"/contactd/residual.joint_residual[{i}]", n, None)
                                                for i, n in enumerate(model.joints)], "N·m"),
        "Log!events": {"searchTerms": [], "minLogLevel": 1, "topicToRender": "/events"},
        "Log!health": {"searchTerms": [], "minLogLevel": 1, "topicToRender": "/health"},
    }
    for s in model.segments:
        n = s["name"]
        cfg[f"Plot!{n}"] = plot(f"{n}: wrench at its sensor and detection levels", [
            (f"/contactd/wrench/{n}.force_norm", "|f| N", s["color"]),
            (f"/contactd/wrench/{n}.force_on", "force_on N", s["color"]),
            (f"/contactd/wrench/{n}.torque_norm", "|m| N·m", "#444444"),
            (f"/contactd/wrench/{n}.moment_on", "moment_on N·m", "#444444")], "N, N·m")

    def column(ids):
        if len(ids) == 1:
            return ids[0]
        return {"first": ids[0], "second": column(ids[1:]), "direction": "column",
                "splitPercentage": 100 / len(ids)}
    right = column(["Plot!joints"] + [f"Plot!{s['name']}" for s in model.segments] + ["Log!events"])
    return {"configById": cfg, "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1},
            "layout": {"first": {"first": "3D!contactd", "second": "Log!health", "direction": "column",
                                 "splitPercentage": 80},
                       "second": right, "direction": "row", "splitPercentage": 55}}


def layout_path(path):
    return os.path.splitext(path)[0] + ".layout.json"


def _clean(d, drop):
    return {k: v for k, v in d.items() if k not in drop}


def _arrow_wire(origin, v, n, length, rgba, diameter):
    u = [v[0] / n, v[1] / n, v[2] / n]
    q = cdmodel.quaternion(along(u))
    head = min(0.05, 0.35 * length)
    return pbwire.arrow(origin, q, max(length - head, 1e-4), diameter, head, diameter * 2.6, rgba)
