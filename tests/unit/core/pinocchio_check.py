#!/usr/bin/env python3
"""Cross-check `contactd-model dynamics` against Pinocchio, an independent
rigid-body library (PyPI `pin`), on the reference rig.

For random states: M (CRBA), g, n = g - C^T qd (Pinocchio's Coriolis matrix),
p = M qd for the joints; for the base F/T sensor, whose frame does not move,
its virtual-joint momentum p_s = [L; H about the sensor origin] of the whole
moving system (Pinocchio's centroidal momentum moved to the sensor origin)
and n_s = -(gravity wrench of everything above the sensor).

usage: pinocchio_check.py CONTACTD_MODEL [CONFIG]   exits 0 when all agree.
"""
import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np

try:
    import pinocchio as pin
except ImportError:
    print("pinocchio_check: pinocchio is not installed (scripts/install-deps.sh installs PyPI 'pin')")
    sys.exit(2)

tool = sys.argv[1]
config = sys.argv[2] if len(sys.argv) > 2 else "config/rig.yaml"
urdf = "config/rig.urdf"
LOCK = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
SENSOR_ORIGIN = np.array([0.0, 0.0, 0.04])  # base_ft_joint origin in rig_mount

full = pin.buildModelFromUrdf(urdf)
qref = pin.neutral(full)
lock_ids = []
for name, v in LOCK.items():
    jid = full.getJointId(name)
    lock_ids.append(jid)
    qref[full.joints[jid].idx_q] = v
model = pin.buildReducedModel(full, lock_ids, qref)
data = model.createData()
assert model.nq == 7, model.nq
model.gravity.linear = np.array([0.0, 0.0, -9.81])

# The mount's own inertial (world-fixed, not carried by the base sensor):
# Pinocchio folds it into the universe together with panda_link0.
root = ET.parse(urdf).getroot()
mount = root.find("./link[@name='rig_mount']/inertial")
m_mount = float(mount.find("mass").get("value"))
c_mount = np.array([float(x) for x in mount.find("origin").get("xyz").split()])

rng = np.random.default_rng(7)
lo = np.array([-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8])
hi = np.array([2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8])
worst = {"M": 0.0, "g": 0.0, "n": 0.0, "p": 0.0, "base_p": 0.0, "base_n": 0.0}
for trial in range(5):
    q = lo + (hi - lo) * rng.random(7)
    qd = rng.uniform(-2, 2, 7)
    out = subprocess.run([tool, "dynamics", "--config", config,
                          "--q", ",".join(repr(float(x)) for x in q),
                          "--qd", ",".join(repr(float(x)) for x in qd)],
                         check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, qd)
    n = g - C.T @ qd
    worst["M"] = max(worst["M"], np.abs(np.array(d["M"]) - M).max())
    worst["g"] = max(worst["g"], np.abs(np.array(d["g"]) - g).max())
    worst["n"] = max(worst["n"], np.abs(np.array(d["n"]) - n).max())
    worst["p"] = max(worst["p"], np.abs(np.array(d["p"]) - M @ qd).max())

    # Base sensor: whole-system momentum and weight. Pinocchio's com/mass
    # cover the moving bodies; panda_link0 (above the sensor but welded to
    # the root) sits in the universe inertia together with the mount.
    hg = pin.computeCentroidalMomentum(model, data, q, qd)
    c_all = data.com[0].copy()
    m_all = data.mass[0]
    Iu = model.inertias[0]
    m_up = m_all + Iu.mass - m_mount
    c_up = (m_all * c_all + Iu.mass * Iu.lever - m_mount * c_mount) / m_up
    L = hg.linear
    H = hg.angular + np.cross(c_all - SENSOR_ORIGIN, L)
    base = next(s for s in d["sensors"] if s["name"] == "base_ft")
    worst["base_p"] = max(worst["base_p"], np.abs(np.array(base["p"]) - np.concatenate([L, H])).max())
    W = m_up * np.array([0.0, 0.0, -9.81])
    n_s = -np.concatenate([W, np.cross(c_up - SENSOR_ORIGIN, W)])
    worst["base_n"] = max(worst["base_n"], np.abs(np.array(base["n"]) - n_s).max())

tol = {"M": 1e-10, "g": 1e-9, "n": 1e-9, "p": 1e-10, "base_p": 1e-10, "base_n": 1e-9}
bad = [k for k in worst if not worst[k] < tol[k]]
print("pinocchio %s vs contactd-model: " % pin.__version__ +
      ", ".join("%s %.2e" % (k, v) for k, v in worst.items()))
if bad:
    print("pinocchio_check: MISMATCH in " + ", ".join(bad))
    sys.exit(1)
