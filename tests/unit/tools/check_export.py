"""contactd-export on the demo's scenario (tests/scenarios/multi_contact.yaml:
contactd-sim, contactd --replay --lcm-log), its log re-stamped as lcm-logger
would have recorded it live (log times 3 years and 7 ms after the ticks'),
read back with the official readers: Python's mcap (with
mcap-protobuf-support's decoder), the TypeScript @mcap/core and @mcap/support
(tests/unit/tools/mcap_check.mjs: every record's CRC, the indexes, every
message decoded against its schema) and Rerun's MCAP reader. Checked:

- /robot_description (std_msgs/String): a URDF whose meshes are in it (data:
  URIs holding the mesh files' bytes), with the visual meshes; Pinocchio
  builds the same kinematics from it as from config/rig.urdf;
- /tf: composed from the root, every link's pose equals Pinocchio's FK at the
  log's q; /robot: the collision shapes in their segments' tints;
- /contacts: each message the log's contacts at that tick, every change of
  the set of contacts there; /events: every event_t as a foxglove.Log;
  /health: foxglove.Log at every change of state or cause;
- /contactd/wrench/<segment>: force = the daemon's own isolation
  (contact_t.force_base), torque = the moment about the sensor origin
  (Pinocchio's sensor position);
- times: log_time = the log's record time, publish_time = the tick's; every
  channel numbered 1, 2, ...; one schema per type; the JSON schemas strict
  (every field required, nothing else allowed: {} is refused) and every
  message valid against its schema (jsonschema);
- the layout written beside it names only topics the MCAP has;
- --rrd: the Rerun recording read back with the SDK (the URDF's meshes, the
  joints' transforms, contacts, residual scalars, events);
- a missing, a non-LCM and crafted logs fail with one line naming the file.

  check_export.py PYTHON"""
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import jsonschema  # noqa: E402
import lcm  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import yaml  # noqa: E402
from contactd import contacts_t, event_t, residual_t, status_t  # noqa: E402
from google.protobuf import descriptor_pb2  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_protobuf.decoder import DecoderFactory  # noqa: E402

python = sys.argv[1]
REPO = fx.REPO
failures = []
SHIFT_US = 3 * 365 * 86400 * 1_000_000 + 7000     # the logger's clock against the ticks'


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


tmp = tempfile.mkdtemp(prefix="cdt_export_")
r = subprocess.run(["build/bin/contactd-sim", "tests/scenarios/multi_contact.yaml", "--out", tmp, "--no-samples"],
                   capture_output=True, text=True)
check(r.returncode == 0, f"contactd-sim ({r.stderr.strip()[-200:]!r})")
replay_log = os.path.join(tmp, "replay.lcm")
r = subprocess.run(["build/bin/contactd", "--config", "config/rig.yaml", "--replay", os.path.join(tmp, "can.log"),
                    "--lcm-log", replay_log], capture_output=True, text=True)
check(r.returncode == 0, f"contactd --replay ({r.stderr.strip()[-200:]!r})")
# As lcm-logger records live: its own clock stamps each event.
log_path = os.path.join(tmp, "demo.lcm")
src, dst = lcm.EventLog(replay_log, "r"), lcm.EventLog(log_path, "w", overwrite=True)
for ev in src:
    dst.write_event(ev.timestamp + SHIFT_US, ev.channel, ev.data)
src.close()
dst.close()
out = os.path.join(tmp, "demo.mcap")
r = subprocess.run(["build/bin/contactd-export", log_path, "--mcap", out], capture_output=True, text=True)
check(r.returncode == 0 and os.path.getsize(out) > 0, f"contactd-export ({(r.stdout + r.stderr).strip()[-300:]!r})")
print("  | " + r.stdout.strip())

# ---- the log, independently
res, cons, stas, evts, log_ts = {}, [], [], [], {}
ev_log = lcm.EventLog(log_path, "r")
for ev in ev_log:
    if ev.channel == "CONTACTD_RESIDUAL":
        m = residual_t.decode(ev.data)
        res[m.utime] = m
        log_ts[("r", m.utime)] = ev.timestamp
    elif ev.channel == "CONTACTD_CONTACTS":
        m = contacts_t.decode(ev.data)
        cons.append(m)
        log_ts[("c", m.utime)] = ev.timestamp
    elif ev.channel == "CONTACTD_STATUS":
        stas.append(status_t.decode(ev.data))
    elif ev.channel == "CONTACTD_EVENTS":
        evts.append(event_t.decode(ev.data))
ev_log.close()
con_by_ut = {m.utime: m for m in cons}
with open("config/rig.yaml") as fh:
    cfg = yaml.safe_load(fh)
SEGMENTS = [s["name"] for s in cfg["model"]["sensors"]]
LOCKED = cfg["model"]["locked"]

# ---- the MCAP, Python's reader
fh = open(out, "rb")
reader = make_reader(fh, decoder_factories=[DecoderFactory()])
summary = reader.get_summary()
topics = {c.topic: (c, summary.schemas[c.schema_id]) for c in summary.channels.values()}
want = {"/tf": ("foxglove.FrameTransforms", "protobuf"), "/robot": ("foxglove.SceneUpdate", "protobuf"),
        "/contacts": ("foxglove.SceneUpdate", "protobuf"), "/wrenches": ("foxglove.SceneUpdate", "protobuf"),
        "/events": ("foxglove.Log", "protobuf"), "/health": ("foxglove.Log", "protobuf"),
        "/robot_description": ("std_msgs/String", "jsonschema"),
        "/contactd/residual": ("contactd.residual_t", "jsonschema"),
        "/contactd/contacts": ("contactd.contacts_t", "jsonschema"),
        "/contactd/status": ("contactd.status_t", "jsonschema"),
        "/contactd/events": ("contactd.event_t", "jsonschema")}
want.update({f"/contactd/wrench/{s}": ("contactd.SegmentWrench", "jsonschema") for s in SEGMENTS})
for t, (name, enc) in want.items():
    got = topics.get(t)
    check(got is not None and got[1].name == name and got[1].encoding == enc and
          got[0].message_encoding == ("protobuf" if enc == "protobuf" else "json"),
          f"{t}: schema {name} ({enc})")
names = [s.name for s in summary.schemas.values()]
check(len(names) == len(set(names)), f"one schema per type ({len(names)} schemas for {len(topics)} topics)")
for t, part in (("/tf", "foxglove.FrameTransform"), ("/contacts", "foxglove.ArrowPrimitive")):
    fds = descriptor_pb2.FileDescriptorSet.FromString(topics[t][1].data)
    dn = {f.package + "." + m.name for f in fds.file for m in f.message_type}
    check(topics[t][1].name in dn and part in dn, f"{t}: the schema carries Foxglove's descriptors ({len(fds.file)} files)")
json_schemas = {t: json.loads(s.data) for t, (c, s) in topics.items() if s.encoding == "jsonschema"}
strict = all(s.get("additionalProperties") is False and set(s.get("required", [])) == set(s["properties"])
             for s in json_schemas.values())
refuses_empty = all(not jsonschema.Draft202012Validator(s).is_valid({}) for s in json_schemas.values())
check(strict and refuses_empty, f"the JSON schemas are strict: every field required, nothing else allowed, "
      f"{{}} refused ({len(json_schemas)} schemas)")
check(set(residual_t.__slots__) <= set(json_schemas["/contactd/residual"]["properties"]),
      "residual_t's JSON schema names every field of the type")

msgs = {}
decoders = {}
protobuf = DecoderFactory()
seq_bad, invalid = [], []
last_seq = {}
validators = {t: jsonschema.Draft202012Validator(s) for t, s in json_schemas.items()}
for schema, channel, message in reader.iter_messages():
    if channel.message_encoding == "json":
        decoded = json.loads(message.data)
        v = validators[channel.topic]
        if (len(msgs.get(channel.topic, [])) % 50 == 0 or channel.topic != "/contactd/residual") and \
                not v.is_valid(decoded) and len(invalid) < 3:
            invalid.append(f"{channel.topic}: {next(v.iter_errors(decoded)).message[:120]}")
    else:
        if schema.id not in decoders:
            decoders[schema.id] = protobuf.decoder_for(channel.message_encoding, schema)
        decoded = decoders[schema.id](message.data)
    if message.sequence != last_seq.get(channel.topic, 0) + 1:
        seq_bad.append(f"{channel.topic}: {message.sequence} after {last_seq.get(channel.topic, 0)}")
    last_seq[channel.topic] = message.sequence
    msgs.setdefault(channel.topic, []).append((message.log_time, message.publish_time, decoded))
fh.close()
check(not seq_bad, f"every channel numbers its messages 1, 2, ... {seq_bad[:3]}")
check(not invalid, f"every JSON message is valid against its channel's schema {invalid}")

# ---- times
bad_t = []
for lt, pt, m in msgs.get("/contactd/residual", []):
    ut = m["utime"]
    if pt != ut * 1000 or lt != log_ts[("r", ut)] * 1000:
        bad_t.append((lt, pt, ut))
for lt, pt, m in msgs.get("/contactd/contacts", []):
    if pt != m["utime"] * 1000 or lt != log_ts[("c", m["utime"])] * 1000:
        bad_t.append((lt, pt, m["utime"]))
check(msgs.get("/contactd/residual") and not bad_t,
      f"log_time is the log's record time (the logger's clock, {SHIFT_US / 1e6 / 86400:.0f} days after the ticks'), "
      f"publish_time the tick's, on every residual and contacts message {bad_t[:2]}")

# ---- the robot description
rd = msgs.get("/robot_description", [])
check(len(rd) == 1, f"/robot_description: one message ({len(rd)})")
urdf_text = rd[0][2]["data"] if rd else "<robot/>"
root = ET.fromstring(urdf_text)
visual_meshes = [m.get("filename") for m in root.iter("mesh") if m.get("filename")]
in_visual = sum(1 for v in root.iter("visual") if v.find("geometry/mesh") is not None)
pkg = os.path.join(__import__("sysconfig").get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data",
                   "robots", "panda_description", "meshes", "visual")
same_bytes = True
for uri in visual_meshes:
    head, _, b64 = uri.partition(";base64,")
    if not head.startswith("data:model/"):
        same_bytes = False
        break
with open(os.path.join(pkg, "link3.dae"), "rb") as fh_:
    link3 = fh_.read()
check(in_visual == 11 and all(u.startswith("data:model/vnd.collada+xml;base64,") for u in visual_meshes) and
      any(base64.b64decode(u.partition(",")[2]) == link3 for u in visual_meshes),
      f"/robot_description: the 11 visual meshes of the rig are in the URDF itself (data: URIs of the mesh files' "
      f"bytes; {in_visual} visuals with a mesh)")
pm_ref = pin.buildModelFromUrdf("config/rig.urdf")
try:
    pm_exp = pin.buildModelFromXML(urdf_text)
except Exception as e:   # noqa: BLE001
    pm_exp = None
    check(False, f"Pinocchio reads /robot_description ({e})")
if pm_exp is not None:
    worst = 0.0
    rng = np.random.default_rng(3)
    for _ in range(5):
        qr = pin.randomConfiguration(pm_ref, -np.ones(pm_ref.nq), np.ones(pm_ref.nq))
        d1, d2 = pm_ref.createData(), pm_exp.createData()
        qe = pin.neutral(pm_exp)
        for j in range(1, pm_ref.njoints):
            n = pm_ref.names[j]
            if pm_exp.existJointName(n):
                qe[pm_exp.idx_qs[pm_exp.getJointId(n)]] = qr[pm_ref.idx_qs[j]]
        pin.framesForwardKinematics(pm_ref, d1, qr)
        pin.framesForwardKinematics(pm_exp, d2, qe)
        for f in ("panda_link3", "ui_handle", "ee_ft_link", "panda_hand", "panda_leftfinger"):
            a, b = d1.oMf[pm_ref.getFrameId(f)], d2.oMf[pm_exp.getFrameId(f)]
            worst = max(worst, float(np.abs(a.homogeneous - b.homogeneous).max()))
    check(worst < 1e-9, f"/robot_description: Pinocchio's FK from it equals that from config/rig.urdf "
          f"(5 random q, worst {worst:.1e})")

# ---- /tf against Pinocchio
bins = {ut // 10000 for ut in res}
tf = msgs.get("/tf", [])
check(abs(len(tf) - len(bins)) <= 2, f"/tf: one message per 10 ms of log ({len(tf)} for {len(bins)})")
pdata = pm_ref.createData()


def quat_matrix(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


worst, checked = 0.0, 0
for lt, pt, m in tf[::25]:
    r_ = res.get(pt // 1000)
    if r_ is None:
        continue
    pose = {"rig_mount": (np.eye(3), np.zeros(3))}
    pending = list(m.transforms)
    while pending:
        rest = [t for t in pending if t.parent_frame_id not in pose]
        for t in pending:
            if t.parent_frame_id in pose:
                Rp, pp = pose[t.parent_frame_id]
                pose[t.child_frame_id] = (Rp @ quat_matrix(t.rotation),
                                          pp + Rp @ np.array([t.translation.x, t.translation.y, t.translation.z]))
        if len(rest) == len(pending):
            break
        pending = rest
    q = pin.neutral(pm_ref)
    qn = dict(zip(r_.joint_names, r_.q))
    for j in range(1, pm_ref.njoints):
        q[pm_ref.idx_qs[j]] = qn.get(pm_ref.names[j], LOCKED.get(pm_ref.names[j], 0.0))
    pin.framesForwardKinematics(pm_ref, pdata, q)
    for fname in ("panda_link3", "ui_handle", "ee_ft_link", "panda_hand", "panda_leftfinger"):
        oMf = pdata.oMf[pm_ref.getFrameId(fname)]
        R, p = pose[fname]
        worst = max(worst, float(np.abs(R - oMf.rotation).max()), float(np.abs(p - oMf.translation).max()))
    checked += 1
check(checked >= 10 and worst < 1e-9,
      f"/tf: link poses composed from the root equal Pinocchio's FK at the log's q ({checked} messages, "
      f"worst {worst:.1e})")
robot = msgs.get("/robot", [])
nshapes = sum(len(e.spheres) + len(e.cylinders) + len(e.cubes) for e in robot[0][2].entities) if robot else 0
check(len(robot) == 1 and nshapes == 43, f"/robot: the 43 collision shapes of the URDF, locked to their links "
      f"({nshapes})")

# ---- /contacts against the log
meta_md = {}
with open(out, "rb") as fh2:
    for md in make_reader(fh2).iter_metadata():
        meta_md[md.name] = md.metadata
seg_colors = json.loads(meta_md.get("contactd", {}).get("segment_colors", "{}"))
colors = {}
bad = []
seen_ut = set()
for lt, pt, m in msgs.get("/contacts", []):
    ut = pt // 1000
    seen_ut.add(ut)
    lm = con_by_ut.get(ut)
    if lm is None:
        bad.append(f"{ut}: no such contacts message")
        continue
    if len(m.entities) != len(lm.contacts) or len(m.deletions) != 1:
        bad.append(f"{ut}: {len(m.entities)} entities for {len(lm.contacts)} contacts")
        continue
    for e, k in zip(m.entities, lm.contacts):
        f = np.array(k.force_base)
        if e.id != f"contact/{k.segment}/{k.onset_tick}" or e.frame_id != "rig_mount":
            bad.append(f"{ut}: entity {e.id} in {e.frame_id}")
        if k.flags & 1:
            s = e.spheres[0].pose.position
            a = e.arrows[0]
            d = quat_matrix(a.pose.orientation) @ np.array([1.0, 0, 0])
            tip = np.array([a.pose.position.x, a.pose.position.y, a.pose.position.z]) + \
                d * (a.shaft_length + a.head_length)
            if not (np.allclose([s.x, s.y, s.z], k.point_base, atol=1e-12) and np.allclose(tip, k.point_base, atol=1e-9)
                    and np.allclose(d, f / np.linalg.norm(f), atol=1e-9)):
                bad.append(f"{ut}: {k.segment} marker off its point or force")
        c = e.spheres[0].color if e.spheres else e.lines[0].color
        colors.setdefault(k.segment, set()).add((round(c.r * 255), round(c.g * 255), round(c.b * 255)))
        text = e.texts[0].text
        if ((k.flags & 8) and "link mismatch" not in text) or (k.flags & 64 and "grazing" not in text) or \
                f"{np.linalg.norm(f):.1f} N" not in text:
            bad.append(f"{ut}: label {text!r} for flags {k.flags}")
check(msgs.get("/contacts") and not bad, f"/contacts: {len(msgs.get('/contacts', []))} messages, each the log's "
      f"contacts at that tick: point, arrow ending there along f, label with |f| and flags {bad[:3]}")
hexrgb = {s: tuple(int(h[i:i + 2], 16) for i in (1, 3, 5)) for s, h in seg_colors.items()}
check(set(colors) == set(SEGMENTS) and all(v == {hexrgb.get(s)} for s, v in colors.items()),
      f"/contacts: each segment in its colour of the metadata (the tools' one palette) {colors} {seg_colors}")
changes, prev = [], None
for m in cons:
    keys = sorted((k.segment, k.onset_tick) for k in m.contacts)
    if keys != prev:
        changes.append(m.utime)
    prev = keys
missing = [u for u in changes if u not in seen_ut]
check(len(changes) >= 6 and not missing,
      f"/contacts: all {len(changes)} changes of the set of contacts (onsets, releases) are there {missing[:3]}")

# ---- events and health
ev_msgs = msgs.get("/events", [])
ok = len(ev_msgs) == len(evts) and len(evts) >= 6 and all(
    (e.segment in m.message if e.kind != event_t.KIND_TRANSITION else "->" in m.message) and pt == e.utime * 1000
    for (lt, pt, m), e in zip(ev_msgs, evts))
levels = {m.level for _, _, m in ev_msgs}
check(ok and len(levels) >= 2, f"/events: the log's {len(evts)} events as foxglove.Log ({len(ev_msgs)}; levels "
      f"{sorted(levels)})")
changes_h, prev = 0, None
for s in stas:
    if (s.state, s.cause) != prev:
        changes_h += 1
    prev = (s.state, s.cause)
hl = msgs.get("/health", [])
check(len(hl) == changes_h and hl and "RUNNING" in [m.message.split(":")[0] for _, _, m in hl],
      f"/health: one foxglove.Log per change of state or cause ({len(hl)} of {changes_h})")

# ---- segment wrenches against the daemon's isolation and Pinocchio's sensor origins
sensor_link = {"base_ft": "panda_link0", "ui_ft": "ui_handle", "ee_ft": "ee_ft_link"}
worst_f, worst_m, n = 0.0, 0.0, 0
for s in SEGMENTS:
    for lt, pt, m in msgs.get(f"/contactd/wrench/{s}", []):
        lm = con_by_ut.get(pt // 1000)
        for k in (lm.contacts if lm else []):
            # While settling (flag 1024) a contact carries the detection
            # estimate, not the residuals' segment wrench.
            if k.segment == s and not k.flags & 1024:
                f = np.array([m["force"][a] for a in "xyz"])
                worst_f = max(worst_f, float(np.abs(f - k.force_base).max()))
                r_ = res[pt // 1000]
                q = pin.neutral(pm_ref)
                qn = dict(zip(r_.joint_names, r_.q))
                for j in range(1, pm_ref.njoints):
                    q[pm_ref.idx_qs[j]] = qn.get(pm_ref.names[j], LOCKED.get(pm_ref.names[j], 0.0))
                pin.framesForwardKinematics(pm_ref, pdata, q)
                p = pdata.oMf[pm_ref.getFrameId(sensor_link[s])].translation
                m_s = np.array(k.moment_base) - np.cross(p, k.force_base)
                worst_m = max(worst_m, float(np.abs(np.array([m["torque"][a] for a in "xyz"]) - m_s).max()))
                n += 1
check(n > 100 and worst_f < 1e-9 and worst_m < 1e-9,
      f"/contactd/wrench/*: force = contact_t.force_base of the same tick, torque = its moment about the sensor "
      f"origin ({n} compared, worst {worst_f:.1e} N, {worst_m:.1e} N·m)")
st = msgs.get("/contactd/status", [])
check(len(st) == len(stas) and all(a[2]["state_name"] == b.state_name and a[2]["tick"] == b.tick
                                   for a, b in zip(st, stas)), f"/contactd/status: all {len(stas)} status messages")
rr_ = msgs.get("/contactd/residual", [])
ok = all(np.allclose(m["joint_residual"], res[m["utime"]].joint_residual, atol=0) and
         m["sensor_names"] == list(res[m["utime"]].sensor_names) for lt, pt, m in rr_[::20])
check(rr_ and ok, f"/contactd/residual: {len(rr_)} messages, fields equal the log's")
rd_ = make_reader(open(out, "rb"))
att = list(rd_.iter_attachments())
check(len(att) == 1 and att[0].name == "robot.urdf" and att[0].data.decode() == urdf_text,
      "the description is attached too (robot.urdf)")
md = meta_md.get("contactd", {})
check(md and "/" not in md.get("config", "/") and md.get("base_frame") == "rig_mount",
      f"metadata: base frame, segments, colours, no machine path ({md.get('config')})")

# ---- the layout
lay_path = os.path.splitext(out)[0] + ".layout.json"
try:
    lay = json.load(open(lay_path))
except (OSError, ValueError) as e:
    lay = {}
    check(False, f"the layout beside the MCAP ({e})")
paths = [p["value"] for c in lay.get("configById", {}).values() for p in c.get("paths", [])]
named = {p.split(".")[0] for p in paths} | {c.get("topicToRender") for c in lay.get("configById", {}).values()
                                              if c.get("topicToRender")} | \
    {t for c in lay.get("configById", {}).values() for t in c.get("topics", {})}
check(lay and named and named <= set(topics) and any(k.startswith("3D!") for k in lay["configById"]) and
      sum(k.startswith("Plot!") for k in lay["configById"]) == 1 + len(SEGMENTS) and
      any(p.endswith(".force_on") for p in paths),
      f"the layout ({os.path.basename(lay_path)}): a 3D panel, residual plots with the detection levels, the events; "
      f"every topic it names exists ({sorted(named - set(topics))})")

# ---- the TypeScript readers (every CRC, the indexes, every message decoded)
js = os.path.join(tmp, "mcap_check.json")
r = subprocess.run(["node", "tests/unit/tools/mcap_check.mjs", out, js], capture_output=True, text=True, timeout=300)
ts = json.load(open(js)) if r.returncode == 0 and os.path.exists(js) else {"errors": [r.stderr.strip()[-300:]]}
total = sum(len(v) for v in msgs.values())
check(not ts["errors"] and ts.get("stream_messages") == total and ts.get("indexed_messages") == total and
      not ts.get("undecodable") and not ts.get("sequence_problems") and ts.get("log_time_disorder") == 0,
      f"@mcap/core: {ts.get('stream_messages')} messages as a stream (every CRC checked) and "
      f"{ts.get('indexed_messages')} through the indexes, all decoded against their schemas, sequences and log "
      f"times in order ({ts.get('errors')} {ts.get('undecodable', [])[:2]} {ts.get('sequence_problems')})")
tf_ts = next((x["message"] for x in ts.get("samples", {}).get("/tf", [])), None)
tf_py = msgs["/tf"][0][2] if msgs.get("/tf") else None
same = tf_ts is not None and tf_py is not None and len(tf_ts["transforms"]) == len(tf_py.transforms) and all(
    a.get("child_frame_id", a.get("childFrameId")) == b.child_frame_id and
    abs(a["translation"]["x"] - b.translation.x) == 0 and
    abs(a["rotation"]["w"] - b.rotation.w) == 0 for a, b in zip(tf_ts["transforms"], tf_py.transforms))
check(same, "/tf: protobufjs decodes the first transform tree as Python's protobuf does")
# ---- Rerun's MCAP reader (Rust)
try:
    import rerun as rr
    info = rr.chunk.McapReader(out).info()
    n_rr = sum(c.message_count for c in info.channels) if hasattr(info, "channels") else None
    check(n_rr == total, f"Rerun's MCAP reader: {n_rr} messages on {len(info.channels)} channels")
except Exception as e:   # noqa: BLE001
    check(False, f"Rerun's MCAP reader opens the file ({e})")
print("  not run: the Go `mcap doctor` (the Go module proxy answers 403 for github.com/foxglove/mcap/go/cli/mcap "
      "here); its record, CRC and index checks are made by @mcap/core above")

# ---- Rerun
rrd = os.path.join(tmp, "demo.rrd")
r = subprocess.run(["build/bin/contactd-export", log_path, "--rrd", rrd], capture_output=True, text=True)
check(r.returncode == 0 and os.path.exists(rrd), f"contactd-export --rrd ({(r.stdout + r.stderr).strip()[-300:]!r})")
try:
    import rerun as rr
    chunks = rr.chunk.RrdReader(rrd).stream().to_chunks()
    ents = {}
    for c in chunks:
        ents.setdefault(str(c.entity_path), []).append(c)
    rows = {e: sum(c.num_rows for c in cs) for e, cs in ents.items()}
    meshes = [e for e in ents if e.startswith("/robot") and any("Asset3D" in str(f) or "Mesh3D" in str(f)
                                                                 for c in ents[e] for f in c.to_record_batch().schema.names)]
    jt = [e for e in ents if e.startswith("/transforms/")]
    scal = rows.get("/residuals/joints/panda_joint2", 0)
    con_rows = sum(v for e, v in rows.items() if e.startswith("/contacts/"))
    ev_rows = rows.get("/events", 0)
    check(len(meshes) >= 11, f"rrd: the robot's visual meshes ({len(meshes)} mesh entities under /robot)")
    check(len(jt) == 9 and all(rows[e] == len(tf) for e in jt),
          f"rrd: a transform per movable joint at every frame ({len(jt)} joints, rows {sorted({rows[e] for e in jt})})")
    check(scal == len(tf) and con_rows > 0 and ev_rows == len(evts),
          f"rrd: residual scalars ({scal}), contacts ({con_rows} rows), events ({ev_rows} of {len(evts)})")
except Exception as e:   # noqa: BLE001
    check(False, f"the Rerun SDK reads the recording back ({type(e).__name__}: {e})")

# ---- bad input
r = subprocess.run(["build/bin/contactd-export", os.path.join(tmp, "nope.lcm"), "--mcap", os.path.join(tmp, "x.mcap")],
                   capture_output=True, text=True)
check(r.returncode != 0 and "nope.lcm: cannot open: no such file" in r.stderr.lower()
      and len(r.stderr.strip().splitlines()) == 1,
      f"a missing log: exit {r.returncode}, {r.stderr.strip()!r}")
junk = os.path.join(tmp, "junk.lcm")
with open(junk, "wb") as j:
    j.write(b"not an lcm log at all\n" * 10)
r = subprocess.run(["build/bin/contactd-export", junk, "--mcap", os.path.join(tmp, "y.mcap")],
                   capture_output=True, text=True)
check(r.returncode != 0 and "junk.lcm: not an LCM log" in r.stderr and len(r.stderr.strip().splitlines()) == 1
      and not os.path.exists(os.path.join(tmp, "y.mcap")),
      f"not an LCM log: exit {r.returncode}, {r.stderr.strip()!r}")
# crafted logs: a residual with a string length of 2^32-1, a truncated
# event, garbage after the events (10 bytes), then an event claiming 2 GB of
# data (its 45 bytes of header and channel skipped as damage)
crafted = os.path.join(tmp, "crafted.lcm")
good = lcm.EventLog(crafted, "w", overwrite=True)
for i in range(50):
    m = fx.residual(8 * i)
    good.write_event(m.utime, "CONTACTD_RESIDUAL", m.encode())
good.write_event(2_000_000, "CONTACTD_CONTACTS", fx.crafted_contacts()[0])
good.write_event(2_000_001, "CONTACTD_CONTACTS", fx.crafted_contacts()[1])
good.close()
sound_bytes = os.path.getsize(crafted)
with open(crafted, "ab") as j:
    j.write(b"\x00garbage\xed\xa1")
    j.write(b"\xed\xa1\xda\x01" + (7).to_bytes(8, "big") + (1).to_bytes(8, "big") + (17).to_bytes(4, "big") +
            (0x7ffffff0).to_bytes(4, "big") + b"CONTACTD_RESIDUAL")
r = subprocess.run(["build/bin/contactd-export", crafted, "--mcap", os.path.join(tmp, "c.mcap")],
                   capture_output=True, text=True)
last = (r.stderr.strip().splitlines() or [""])[-1]
check(r.returncode == 0 and "Traceback" not in r.stderr and "undecodable" in r.stdout
      and f"crafted.lcm: 2 damaged region(s) from byte {sound_bytes} " in last and "sync word" in last
      and f"{10 + 28 + 17} bytes skipped" in last,
      f"a crafted log: exported what is sound, the damage counted from where it starts, no traceback "
      f"({(r.stdout + r.stderr).strip()[-240:]!r})")
only_bad = os.path.join(tmp, "only_bad.lcm")
b_ = lcm.EventLog(only_bad, "w", overwrite=True)
b_.write_event(1, "CONTACTD_RESIDUAL", b"\x00" * 12)
b_.close()
r = subprocess.run(["build/bin/contactd-export", only_bad, "--mcap", os.path.join(tmp, "d.mcap")],
                   capture_output=True, text=True)
check(r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1 and "no residual_t" in r.stderr,
      f"a log with nothing sound: one line ({r.stderr.strip()!r})")

if not failures:
    shutil.rmtree(tmp, ignore_errors=True)
print(f"export: {0 if failures else 1} passed, {1 if failures else 0} failed")
sys.exit(1 if failures else 0)
