"""The robot model as contactd loads it, for the tools: read from
`contactd-model info --json --config FILE` (the core's own load of the
configuration: the URDF with the links, joints and sensors the YAML adds,
`between:` sensors included), never from the YAML or the URDF again.

Model.poses() is the tools' one forward kinematics (the view's server, the
exports, the plots); Model.urdf_text() writes the description as a URDF for
the programs that draw a robot from one (the browser page, Foxglove,
Rerun), with its mesh references chosen by the caller.
"""
import json
import math
import os
import subprocess
from xml.sax.saxutils import quoteattr

import numpy as np

from . import colors, program


class ModelError(Exception):
    """One line: what is wrong, naming the file."""


def rpy(R):
    """URDF roll-pitch-yaw of a rotation matrix (R = Rz(y) Ry(p) Rx(r))."""
    sp = -R[2][0]
    if abs(sp) < 1 - 1e-12:
        return (math.atan2(R[2][1], R[2][2]), math.asin(sp), math.atan2(R[1][0], R[0][0]))
    # pitch at ±90°: roll and yaw turn about the same axis; all in yaw
    return (0.0, math.copysign(math.pi / 2, sp), math.atan2(-R[0][1], R[1][1]))


def quaternion(R):
    """(x, y, z, w) of a rotation matrix (Shepperd's method: stable for every R)."""
    t = R[0][0] + R[1][1] + R[2][2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        return ((R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s, 0.25 * s)
    i = max(range(3), key=lambda k: R[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + R[i][i] - R[j][j] - R[k][k]) * 2
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (R[j][i] + R[i][j]) / s
    q[k] = (R[k][i] + R[i][k]) / s
    q[3] = (R[k][j] - R[j][k]) / s
    return tuple(q)


def axis_angle(axis, a):
    """Rotation by a about the unit axis (an array of angles gives a stack)."""
    x, y, z = axis
    c, s = np.cos(a), np.sin(a)
    v = 1 - c
    R = np.empty(np.shape(a) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = c + x * x * v, x * y * v - z * s, x * z * v + y * s
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = y * x * v + z * s, c + y * y * v, y * z * v - x * s
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = z * x * v - y * s, z * y * v + x * s, c + z * z * v
    return R


class Joint:
    """One joint of the description: parent and child link, origin (R0, p0)
    in the parent link frame, unit axis in the joint frame."""
    __slots__ = ("name", "type", "parent", "child", "p0", "R0", "axis", "from_config")

    def transform(self, qv):
        """(R, p) of the child link in the parent link frame at joint value qv
        (a number, or an array: then stacks)."""
        if self.type in ("revolute", "continuous"):
            return self.R0 @ axis_angle(self.axis, qv), np.broadcast_to(self.p0, np.shape(qv) + (3,))
        if self.type == "prismatic":
            qv = np.asarray(qv, dtype=float)
            return (np.broadcast_to(self.R0, qv.shape + (3, 3)),
                    self.p0 + (qv[..., None] * (self.R0 @ self.axis)))
        shape = np.shape(qv)
        return np.broadcast_to(self.R0, shape + (3, 3)), np.broadcast_to(self.p0, shape + (3,))


class Model:
    """The model of one configuration.

    joints: the actuated joints, in the order of every joint vector; locked:
    {joint: value}; root: the root link (the base frame of every contactd
    message); tree: every joint, parents first; links: {name: info's link
    (mass, shapes, visuals, segment)}; segments: one per sensor, in the
    configuration's order, {name, joint, link (the sensor frame's link),
    links, parent, children, color, tint}; link_segment: link -> segment
    (links above every sensor are in none)."""

    def __init__(self, info, config=None):
        self.info, self.config = info, config
        self.joints = list(info["joints"])
        self.locked = {x["name"]: x["value"] for x in info["locked"]}
        self.root, self.urdf, self.robot = info["root"], info["urdf"], info.get("robot") or "robot"
        self.tree = []
        for j in info["tree"]:
            jt = Joint()
            jt.name, jt.type, jt.parent, jt.child = j["name"], j["type"], j["parent"], j["child"]
            jt.p0, jt.R0 = np.array(j["xyz"], dtype=float), np.array(j["R"], dtype=float).reshape(3, 3)
            jt.axis, jt.from_config = np.array(j["axis"], dtype=float), j["from"] == "config"
            self.tree.append(jt)
        self.joint_by_child = {j.child: j for j in self.tree}
        self.links = {ln["name"]: ln for ln in info["links"]}
        names = [s["name"] for s in info["sensors"]]
        self.colors = colors.segment_colors(names)
        self.segments = []
        for s in info["sensors"]:
            seg = next(g for g in info["segments"] if g["name"] == s["name"])
            self.segments.append({"name": s["name"], "joint": s["joint"], "link": s["link"], "kind": s["kind"],
                                  "links": list(seg["links"]), "parent": s["parent"],
                                  "children": [c["name"] for c in info["sensors"] if c["parent"] == s["name"]],
                                  "color": self.colors[s["name"]], "tint": colors.tint(self.colors[s["name"]])})
        self.link_segment = {ln: s["name"] for s in self.segments for ln in s["links"]}

    # ---- kinematics

    def joint_values(self, q_by_name, n=None):
        """{joint: value or array} for every movable joint of the tree: the
        given ones, else the locked value, else 0."""
        out = {}
        for j in self.tree:
            if j.type in ("revolute", "continuous", "prismatic"):
                v = q_by_name.get(j.name)
                out[j.name] = v if v is not None else self.locked.get(j.name, 0.0)
        return out

    def poses(self, q_by_name, n=None):
        """{link: (R, p)} in the base (root link) frame at the joint values
        given by name (others: their locked value, else 0). Values may be
        arrays of T instants: then R is T x 3 x 3 and p T x 3; n: T, for
        when no joint of the model is among those given (a log of another
        robot) and every pose is still wanted per instant."""
        qv = self.joint_values(q_by_name)
        shape = (n,) if n is not None else ()
        for v in qv.values():
            if n is None and np.ndim(v):
                shape = np.shape(v)
                break
        pose = {self.root: (np.broadcast_to(np.eye(3), shape + (3, 3)), np.zeros(shape + (3,)))}
        for j in self.tree:
            Rp, pp = pose[j.parent]
            v = qv.get(j.name, 0.0)
            R, p = j.transform(np.broadcast_to(v, shape) if shape else v)
            pose[j.child] = (np.broadcast_to(Rp @ R, shape + (3, 3)),
                             np.broadcast_to(pp + (Rp @ p[..., None])[..., 0], shape + (3,)))
        return pose

    def local_transforms(self, q_by_name):
        """[(joint, R, p)]: each joint's child link in its parent link frame."""
        qv = self.joint_values(q_by_name)
        return [(j,) + tuple(j.transform(qv.get(j.name, 0.0))) for j in self.tree]

    # ---- the description as a URDF

    def urdf_text(self, mesh_uri=None, collision_uri=None, tint_links=False):
        """The description as a URDF: every link with its visuals and
        collision shapes, every joint of the tree (locked ones as written,
        sensor joints as fixed joints). mesh_uri(visual) gives the filename
        written for a visual mesh (default: its resolved file; None leaves
        the visual out); collision_uri likewise for collision meshes. A link
        without a visual is drawn by its collision shapes (as Foxglove's
        "auto" display mode does). tint_links: every visual in its segment's
        tint (colours only, for programs that honour URDF materials)."""
        mesh_uri = mesh_uri or (lambda v: v.get("file"))
        collision_uri = collision_uri or (lambda s: s.get("file") or s.get("uri"))
        out = ['<?xml version="1.0"?>', f"<robot name={quoteattr(self.robot)}>"]

        def origin(x):
            R = np.array(x["R"]).reshape(3, 3)
            r = rpy(R)
            return '<origin xyz="%.17g %.17g %.17g" rpy="%.17g %.17g %.17g"/>' % (*x["xyz"], *r)

        def geometry(x, uri):
            k = x["kind"]
            if k == "box":
                return '<box size="%.17g %.17g %.17g"/>' % tuple(x["size"])
            if k == "sphere":
                return '<sphere radius="%.17g"/>' % x["radius"]
            if k in ("cylinder", "capsule"):   # URDF has no capsule: its cylinder
                return '<cylinder radius="%.17g" length="%.17g"/>' % (x["radius"], x["length"])
            return '<mesh filename=%s scale="%.17g %.17g %.17g"/>' % (quoteattr(uri), *x.get("scale", [1, 1, 1]))

        for name, ln in self.links.items():
            out.append(f"  <link name={quoteattr(name)}>")
            seg = self.link_segment.get(name)
            col = colors.rgb(colors.tint(self.colors[seg])) if (tint_links and seg) else None
            drawn = 0
            for v in ln.get("visuals", []):
                uri = mesh_uri(v) if v["kind"] == "mesh" else ""
                if v["kind"] == "mesh" and not uri:
                    continue
                mat = ""
                rgba = list(col) + [1.0] if col else v.get("rgba")
                if rgba:
                    mat = '<material name="%s_m%d"><color rgba="%.4g %.4g %.4g %.4g"/></material>' % (name, drawn, *rgba)
                out.append(f"    <visual>{origin(v)}<geometry>{geometry(v, uri)}</geometry>{mat}</visual>")
                drawn += 1
            for s in ln.get("shapes", []):
                uri = collision_uri(s) if s["kind"] == "mesh" else ""
                if s["kind"] == "mesh" and not uri:
                    continue
                out.append(f"    <collision>{origin(s)}<geometry>{geometry(s, uri)}</geometry></collision>")
            if ln.get("mass", 0) > 0:
                I = ln["inertia"]
                out.append('    <inertial><origin xyz="%.17g %.17g %.17g"/><mass value="%.17g"/>'
                           '<inertia ixx="%.17g" ixy="%.17g" ixz="%.17g" iyy="%.17g" iyz="%.17g" izz="%.17g"/>'
                           '</inertial>' % (*ln["com"], ln["mass"], *I))
            out.append("  </link>")
        for j in self.tree:
            t = j.type if j.type in ("revolute", "continuous", "prismatic", "fixed") else "fixed"
            r = rpy(j.R0)
            lim = '<limit lower="-1e9" upper="1e9" effort="0" velocity="0"/>' if t in ("revolute", "prismatic") else ""
            ax = '<axis xyz="%.17g %.17g %.17g"/>' % tuple(j.axis) if t != "fixed" else ""
            out.append(f"  <joint name={quoteattr(j.name)} type=\"{t}\"><parent link={quoteattr(j.parent)}/>"
                       f"<child link={quoteattr(j.child)}/>"
                       '<origin xyz="%.17g %.17g %.17g" rpy="%.17g %.17g %.17g"/>' % (*j.p0, *r) +
                       f"{ax}{lim}</joint>")
        out.append("</robot>")
        return "\n".join(out) + "\n"

    def meshes(self):
        """The files of every visual mesh that was found, in link order."""
        seen = []
        for ln in self.links.values():
            for v in ln.get("visuals", []):
                if v["kind"] == "mesh" and v.get("file") and v["file"] not in seen:
                    seen.append(v["file"])
        return seen


def default_package_env():
    """The environment a tool gives contactd-model: the published robot
    descriptions that scripts/install-deps.sh installs (PyPI
    example-robot-data, a cmeel prefix) added to AMENT_PREFIX_PATH, so that
    package:// meshes of the reference rig's URDF resolve as for the tests."""
    env = dict(os.environ)
    try:
        import sysconfig
        prefix = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
    except (KeyError, OSError):
        return env
    if os.path.isdir(os.path.join(prefix, "share")):
        parts = [p for p in env.get("AMENT_PREFIX_PATH", "").split(":") if p]
        if prefix not in parts:
            env["AMENT_PREFIX_PATH"] = ":".join(parts + [prefix])
    return env


def load(config):
    """The Model of the configuration file CONFIG, as `contactd-model info`
    reads it. Raises ModelError with contactd-model's own one line."""
    if not config:
        raise ModelError("no configuration given (--config FILE, or $CONTACTD_CONFIG)")
    if not os.path.exists(config):
        raise ModelError(f"{config}: no such configuration file")
    exe = program("contactd-model")
    try:
        r = subprocess.run([exe, "info", "--json", "--config", config], capture_output=True, text=True,
                           timeout=300, env=default_package_env())
    except OSError as e:
        raise ModelError(f"cannot run {exe}: {e.strerror} (run make)")
    except subprocess.TimeoutExpired:
        raise ModelError(f"{exe} info --config {config}: no answer in 300 s")
    if r.returncode != 0:
        lines = [x for x in r.stderr.strip().splitlines() if x and "warning:" not in x and "note:" not in x]
        raise ModelError((lines[-1] if lines else f"{exe} info failed (exit {r.returncode})")
                         .removeprefix("contactd-model: "))
    try:
        info = json.loads(r.stdout)
    except ValueError as e:
        raise ModelError(f"{exe} info --config {config}: not JSON ({e})")
    return Model(info, config)
