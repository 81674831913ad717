#!/usr/bin/env python3
"""HIL driver: contactd live with the device simulators of tests/hil/devsim.py
(tests/hil/test_devices_*.sh), run inside the CAN bed.

  daemon_devices.py cots     rig_cots with contactd as the CANopen master: the
                             CiA 402 drives (python-canopen's LocalNode from
                             their EDS, mapped by contactd-canopen over SDO),
                             the ATI F/T polled, the Robotous RFT started
  daemon_devices.py passive  the same rig with another process as the NMT
                             master and SYNC producer (and the one polling and
                             starting the sensors): contactd only listens
  daemon_devices.py odrive   the arm on ODrive axes (CANSimple, their DBC as
                             published), the same F/T sensors

Each brings its devices up from power-on, reads them against the simulators'
truth, reboots each kind (a fault, then the data resume: a recovery), makes
one fall silent, and injects its faults (EMCY, status bits, error word);
what contactd published is judged by its content and its own times (the bed's
timing is the host's, not a real-time kernel's).
"""
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, "build/gen/python")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lcm  # noqa: E402
import yaml  # noqa: E402
from contactd import residual_t, status_t  # noqa: E402

import devsim  # noqa: E402

URL = os.environ.get("LCM_DEFAULT_URL", "")
if "ttl=0" not in URL:
    sys.exit("LCM_DEFAULT_URL must carry ttl=0, got %r" % URL)
BIN = "build/bin"
FAILS, PASSES = [], [0]
T0 = time.monotonic()
RATE = 50           # the bed's loop and SYNC rate (Python simulators in a user-mode kernel)
MAX_AGE_US = 1000000  # its stalls reach several hundred ms with every simulator in one process
OFF_S = 2.0          # a reboot: this long without power, well beyond the age limit
EDS = "config/profiles/cia402/e35.eds"


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if cond:
        PASSES[0] += 1
    else:
        FAILS.append(what)


def note(what):
    print("[%.1f s] %s" % (time.monotonic() - T0, what), flush=True)


class Sub:
    """The newest residual and status messages, and every status."""

    def __init__(self):
        self.lc = lcm.LCM(URL)
        self.res = None
        self.status = []
        self.nres = 0
        self.lock = threading.Lock()
        self.lc.subscribe("CONTACTD_RESIDUAL", self.on_res)
        self.lc.subscribe("CONTACTD_STATUS", self.on_status)
        self.stop = False
        self.th = threading.Thread(target=self.run, daemon=True)
        self.th.start()

    def run(self):
        while not self.stop:
            self.lc.handle_timeout(50)

    def on_res(self, ch, data):
        m = residual_t.decode(data)
        with self.lock:
            self.res = m
            self.nres += 1

    def on_status(self, ch, data):
        m = status_t.decode(data)
        with self.lock:
            self.status.append(m)

    def last_status(self):
        with self.lock:
            return self.status[-1] if self.status else None

    def wait(self, cond, timeout, what):
        """Waits (bounded by wall time, generous: the bed is slow) until
        cond(status, residual) holds; returns the status that made it hold."""
        t = time.monotonic() + timeout
        while time.monotonic() < t:
            with self.lock:
                s = self.status[-1] if self.status else None
                r = self.res
            if s is not None and cond(s, r):
                return s
            time.sleep(0.05)
        note("timed out waiting for: " + what)
        return None

    def since(self, utime):
        with self.lock:
            return [s for s in self.status if s.utime >= utime]

    def close(self):
        self.stop = True
        self.th.join()


def bed_config(d, mode):
    """rig_cots for the bed: the loop and the SYNC at RATE (the simulators are
    Python in a user-mode kernel), ages the bed's stalls can honour, no
    real-time priority; passive: no frame sent, another master runs the
    buses; odrive: the joints on ODrive axes."""
    with open("config/rig_cots.yaml") as f:
        doc = yaml.safe_load(f)
    doc["observer"]["rate_hz"] = RATE
    doc["observer"]["detect_gain"] = 50
    doc["rt"] = {"priority": 0, "timebase": "samples"}
    doc["health"] = {"recover_ms": 30, "sensor_settle_ms": 100, "init_grace_ms": 2000, "init_timeout_ms": 20000}
    doc["lcm"] = {"url": URL, "status_hz": 20}
    for b in doc["buses"]:
        for m, v in list(b["messages"].items()):
            if isinstance(v, dict):
                v["rate_hz"] = RATE
            else:
                b["messages"][m] = RATE / 2 if m.startswith("ATI") else (RATE if m.startswith("RFT") else 10)
        for n in b.get("canopen", {}).get("nodes", []):
            n["heartbeat_ms"] = 1000
        if mode == "passive":
            b["canopen"]["role"] = "passive"
            b.pop("transmit", None)
    for kind in ("joints", "ft"):
        for dv in doc["devices"][kind]:
            dv["max_age_us"] = MAX_AGE_US
            if kind == "ft":
                dv["stuck_ms"] = 2000
            else:
                dv["pv_tolerance"] = 0.05
                dv["accel_limit"] = 0
    if mode == "odrive":
        odrive_joints(doc)
    path = os.path.join(d, "rig.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    for n in ("rig.urdf", "rig_cots", "profiles"):
        os.symlink(os.path.abspath("config/" + n), os.path.join(d, n))
    return path, doc


ODRIVE_GEAR = 9.0


def odrive_joints(doc):
    """Joints 1-7 on ODrive axes 0-6, their messages as the published DBC
    names them, behind a 9:1 gear (gear_ratio), with the ATI under the base.
    (Not the RFT: its identifiers 0x01, 0x02 and 0x64 are axis 0's heartbeat
    and e-stop and axis 3's SDO in the ODrive's DBC, and one configuration
    has one identifier space.)"""
    doc["dbc"] = [d for d in doc["dbc"] if "drives" not in d and "robotous" not in d] + \
        ["profiles/odrive/odrive-cansimple-0.6.10.dbc"]
    for b in doc["buses"]:
        b["messages"] = {m: v for m, v in b["messages"].items() if not m.startswith(("N", "RFT"))}
        b.pop("canopen", None)
        b.pop("packets", None)
        b["transmit"] = [t for t in b.get("transmit", []) if t["name"] != "rft_start"]
        if not b["transmit"]:
            del b["transmit"]
    doc["model"]["sensors"] = [x for x in doc["model"]["sensors"] if x["name"] != "ee_ft"]
    doc["contact"]["segments"].pop("ee_ft", None)
    doc["devices"]["ft"] = [x for x in doc["devices"]["ft"] if x["name"] != "ee_ft"]
    joints = []
    for ax in range(7):
        bus = doc["buses"][0] if ax < 3 else doc["buses"][1]
        a = f"Axis{ax}"
        bus_msgs = bus["messages"]
        bus_msgs[f"{a}_Get_Encoder_Estimates"] = RATE
        bus_msgs[f"{a}_Get_Torques"] = RATE
        bus_msgs[f"{a}_Heartbeat"] = 10
        joints.append({"name": f"panda_joint{ax + 1}", "position": f"{a}_Get_Encoder_Estimates.Pos_Estimate",
                       "velocity": f"{a}_Get_Encoder_Estimates.Vel_Estimate",
                       "torque": f"{a}_Get_Torques.Torque_Estimate", "gear_ratio": ODRIVE_GEAR,
                       "max_age_us": MAX_AGE_US, "status": f"{a}_Heartbeat.Axis_Error", "fault_bits": 0xFFFFFFFF,
                       "pv_tolerance": 0.05, "accel_limit": 0})
    doc["devices"]["joints"] = joints


# Truth the simulators send: joints at rest at distinct angles with distinct
# torques, wrenches the rig could carry.
Q = [0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]
TAU = [1.5, -20.0, 3.0, 12.0, 0.8, -0.6, 0.25]
W_BASE = [5.0, -3.0, 180.0, 2.0, -1.5, 0.3]
W_EE = [1.5, -2.0, 12.0, 0.2, -0.1, 0.05]


def mat_inv(m):
    n = len(m)
    a = [list(map(float, r)) + [1.0 if i == j else 0.0 for j in range(n)] for i, r in enumerate(m)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(a[r][c]))
        a[c], a[p] = a[p], a[c]
        d = a[c][c]
        a[c] = [x / d for x in a[c]]
        for r in range(n):
            if r != c:
                f = a[r][c]
                a[r] = [x - f * y for x, y in zip(a[r], a[c])]
    return [r[n:] for r in a]


class Rig:
    def __init__(self, doc, mode):
        self.buses = {n: devsim.Bus(n) for n in ("vcan0", "vcan1")}
        self.drives, self.axes = [], []
        if mode != "odrive":
            for j in range(7):
                bus = self.buses["vcan0" if j < 4 else "vcan1"]
                d = devsim.Cia402Drive(bus, j + 1, EDS, 524288, 100 if j < 4 else 50)
                d.q, d.tau = Q[j], TAU[j]
                self.drives.append(d)
        else:
            for j in range(7):
                a = devsim.ODriveAxis(self.buses["vcan0" if j < 3 else "vcan1"], j, ODRIVE_GEAR, RATE)
                a.q, a.tau = Q[j], TAU[j]
                self.axes.append(a)
        cal = next(f for f in doc["devices"]["ft"] if f["name"] == "base_ft")["calibration"]
        self.C = cal
        self.ati = devsim.AtiFt(self.buses["vcan0"], mat_inv(cal), noise=1)
        self.ati.w = list(W_BASE)
        self.rft = None
        if mode != "odrive":
            self.rft = devsim.Rft(self.buses["vcan1"], RATE)
            self.rft.w = list(W_EE)

    def devices(self):
        return self.drives + self.axes + [self.ati] + ([self.rft] if self.rft else [])

    def power_on(self):
        for d in self.devices():
            d.power_on()

    def close(self):
        for d in self.devices():
            d.power_off()
        for b in self.buses.values():
            b.close()


class Master:
    """Another process's part in passive mode: the NMT master (start at
    boot-up), the SYNC producer, the one polling the ATI and starting the
    RFT -- as a robot's motion controller would run the buses."""

    def __init__(self):
        self.p = subprocess.Popen([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                                "canopen_master.py"), str(RATE)],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def stop(self):
        self.p.send_signal(signal.SIGTERM)
        try:
            out, _ = self.p.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.p.kill()
            out, _ = self.p.communicate()
        return out


def start_daemon(d, config):
    err = open(os.path.join(d, "contactd.err"), "w")
    return subprocess.Popen([BIN + "/contactd", "--config", config], stderr=err)


def stop_daemon(p, d):
    p.send_signal(signal.SIGTERM)
    try:
        rc = p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        rc = "killed"
    err = open(os.path.join(d, "contactd.err")).read()
    print("contactd stderr:\n  " + err.strip().replace("\n", "\n  "))
    return rc, err


def names(s, which):
    return list(s.joint_names if which == "joint" else s.sensor_names)


def problem(s, name):
    if name in s.joint_names:
        return s.joint_problem[list(s.joint_names).index(name)]
    return s.sensor_problem[list(s.sensor_names).index(name)]


def read_against_truth(sub, rig, mode, what):
    r = sub.res
    if r is None:
        check(False, what + ": residuals published")
        return
    for j in range(7):
        check(abs(r.q[j] - Q[j]) < 1e-5, "%s: panda_joint%d q %.7f rad vs truth %.7f" % (what, j + 1, r.q[j], Q[j]))
        check(abs(r.qd[j]) < 2e-3, "%s: panda_joint%d qd %.5f rad/s vs truth 0" % (what, j + 1, r.qd[j]))
        tol = 0.02 if mode != "odrive" else 1e-4
        check(abs(r.tau[j] - TAU[j]) < tol, "%s: panda_joint%d tau %.4f N m vs truth %.4f" % (what, j + 1, r.tau[j], TAU[j]))
    sn = list(r.sensor_names)
    b = r.measured[sn.index("base_ft")]
    for k in range(6):
        # ATI: +-1.5 counts of gauge noise and rounding through its calibration.
        tol = 1.5 * sum(abs(x) for x in rig.C[k]) + 1e-9
        check(abs(b[k] - W_BASE[k]) < tol, "%s: base_ft (ATI) w[%d] %.3f vs truth %.3f (within %.3f)" %
              (what, k, b[k], W_BASE[k], tol))
    if rig.rft:
        e = r.measured[sn.index("ee_ft")]
        for k in range(6):
            tol = 0.045 if k < 3 else 0.0006
            check(abs(e[k] - W_EE[k]) < tol, "%s: ee_ft (RFT) w[%d] %.4f vs truth %.4f" % (what, k, e[k], W_EE[k]))


def running(s, r):
    return s.state_name == "RUNNING" and r is not None and r.utime >= s.utime - 2e6


def wait_problem(sub, t_from, name, want, timeout=30):
    """Every problem reported for the device since t_from, until one holds `want`."""
    seen = set()
    t = time.monotonic() + timeout
    while time.monotonic() < t and not any(want in x for x in seen):
        seen |= {problem(x, name) for x in sub.since(t_from)} - {""}
        time.sleep(0.05)
    return seen


def fault_then_recovery(sub, t_from, name, expect_problem, state_after="RUNNING", timeout=60, t_back=None):
    """The device named: its problem reported (and the daemon's state), then
    the daemon back to RUNNING with it valid -- at or after t_back, when the
    device was back (a status before it proves nothing); returns (problems
    seen, recovery status)."""
    seen = set()
    t = time.monotonic() + timeout
    rec = None
    while time.monotonic() < t:
        for s in sub.since(t_from):
            p = problem(s, name)
            if p:
                seen.add(p)
            if any(expect_problem in x for x in seen) and s.state_name == state_after and not p and \
                    (t_back is None or s.utime >= t_back):
                rec = s
                break
        if rec is not None:
            break
        time.sleep(0.1)
    check(any(expect_problem in p for p in seen), "%s: problem '%s' reported (seen %s)" % (name, expect_problem, sorted(seen)))
    check(rec is not None, "%s: recovered: the daemon back to %s with the device valid" % (name, state_after))
    return seen, rec


def mode_run(mode):
    d = tempfile.mkdtemp(prefix="cdd-devices-")
    config, doc = bed_config(d, mode)
    rig = Rig(doc, mode)
    master = None
    p = None
    sub = Sub()
    try:
        note("devices powered on")
        rig.power_on()
        if mode == "passive":
            # The mapping stored in the drives earlier (the cots test writes
            # it over SDO): the drives come up with it.
            for b in (0, 1):
                with open(f"config/rig_cots/drives_can{b}.canopen.yaml") as f:
                    for n in yaml.safe_load(f)["nodes"]:
                        dr = rig.drives[n["id"] - 1]
                        dr.store_mapping(n, lambda p, i=n["id"]: {1: 0x180, 2: 0x280, 3: 0x380, 4: 0x480}[p] + i)
        elif mode != "odrive":
            # The drives' PDO mapping over SDO, from the same files the DBC came from.
            for b in (0, 1):
                m = f"config/rig_cots/drives_can{b}.canopen.yaml"
                r = subprocess.run([BIN + "/contactd-canopen", "write", m, "--iface", f"vcan{b}", "--timeout", "3"],
                                   capture_output=True, text=True)
                check(r.returncode == 0, "contactd-canopen write %s: %s" % (m, (r.stdout + r.stderr).strip()))
                r = subprocess.run([BIN + "/contactd-canopen", "check", m, "--iface", f"vcan{b}", "--timeout", "3"],
                                   capture_output=True, text=True)
                check(r.returncode == 0 and "differs" not in r.stdout,
                      "contactd-canopen check %s: the nodes hold the mapping (%s)" % (m, r.stdout.strip()))
        if mode != "odrive":
            time.sleep(0.3)
            check(all(dr.node.nmt._state == 127 for dr in rig.drives), "drives pre-operational after power-on")
            check(all(dr.syncs == 0 for dr in rig.drives), "no drive sent process data before its start")
        check((not rig.rft or rig.rft.starts == 0) and rig.ati.answers == 0,
              "the sensors silent after power-on (not started, not asked)")
        if mode == "passive":
            master = Master()
            note("another process is the NMT master and SYNC producer")
        p = start_daemon(d, config)
        note("contactd started")
        s = sub.wait(running, 90, "RUNNING")
        check(s is not None, "%s: contactd RUNNING from power-on" % mode)
        if s is None:
            last = sub.last_status()
            if last:
                print("last status: %s (%s); joints %s; sensors %s; frames %s; tx %s" %
                      (last.state_name, last.cause, list(last.joint_problem), list(last.sensor_problem),
                       list(last.bus_frames), list(last.bus_tx_frames)))
            return
        time.sleep(1.0)
        read_against_truth(sub, rig, mode, "after start-up")
        s = sub.last_status()
        tx = dict(zip(s.bus_names, s.bus_tx_frames))
        if mode == "passive":
            check(all(v == 0 for v in tx.values()), "passive: contactd sent nothing (%s)" % tx)
        elif mode == "odrive":
            # The axes stream by themselves: only the ATI's poll goes out.
            check(tx["can0"] > 0 and tx["can1"] == 0, "contactd sent only what is configured: the ATI poll (%s)" % tx)
        else:
            check(all(v > 0 for v in tx.values()), "contactd sent its frames on every bus (%s)" % tx)
            check(all(v == 0 for v in s.bus_tx_unsent), "nothing left unsent (%s)" % list(s.bus_tx_unsent))
        if mode != "odrive":
            check(all(dr.node.nmt._state == 5 for dr in rig.drives), "every drive operational")
        check((not rig.rft or rig.rft.starts >= 1) and rig.ati.answers > 0,
              "the RFT started (%s), the ATI answering (%d)" % (rig.rft.starts if rig.rft else "-", rig.ati.answers))

        # Reboots: each kind falls silent (a fault), comes back as at power-on
        # and is started again where it needs it (a recovery).
        jdev = rig.drives[2] if rig.drives else rig.axes[2]
        u = s.utime
        note("rebooting panda_joint3's drive")
        boots0 = list(s.joint_boots)
        jdev.q = Q[2] = 0.25          # it comes back at another angle
        devsim.reboot(jdev, OFF_S).join()
        _, rec = fault_then_recovery(sub, u, "panda_joint3", "stale", timeout=60, t_back=time.time() * 1e6)
        if rec is not None:
            if mode != "odrive":
                check(rec.joint_boots[2] > boots0[2], "panda_joint3: its boot-up counted (%d -> %d)" %
                      (boots0[2], rec.joint_boots[2]))
                check(jdev.node.nmt._state == 5, "panda_joint3's drive started again (operational)")
            time.sleep(0.5)
            read_against_truth(sub, rig, mode, "after the drive's reboot")
        for dev, name in ((rig.rft, "ee_ft"), (rig.ati, "base_ft")):
            if dev is None:
                continue
            u = sub.last_status().utime
            starts = rig.rft.starts if rig.rft else 0
            note("rebooting %s" % name)
            devsim.reboot(dev, OFF_S).join()
            _, rec = fault_then_recovery(sub, u, name, "stale", timeout=60, t_back=time.time() * 1e6)
            if dev is rig.rft:
                check(rig.rft.starts > starts, "ee_ft: the RFT was started again after its reboot (%d -> %d)" %
                      (starts, rig.rft.starts))
        # Faults the devices report themselves.
        u = sub.last_status().utime
        if rig.drives:
            note("EMCY 0x2310 from panda_joint5's drive, then its reset")
            rig.drives[4].emcy(0x2310, 0x03)
            seen = wait_problem(sub, u, "panda_joint5", "EMCY 0x2310")
            check(any("EMCY 0x2310 (error register 0x03)" in x for x in seen),
                  "panda_joint5: EMCY reported with its error code (%s)" % sorted(seen))
            s = sub.last_status()
            check(any("EMCY 0x2310" in problem(x, "panda_joint5") and x.state_name == "FAULT" for x in sub.since(u)),
                  "a joint's EMCY makes the daemon FAULT (the observer held) while it is in force")
            u2 = time.time() * 1e6
            rig.drives[4].emcy(0x0000, 0x00)
            fault_then_recovery(sub, u, "panda_joint5", "EMCY", timeout=60, t_back=u2)
        else:
            note("panda_joint5's axis reports an error")
            rig.axes[4].error = 0x00000040   # MISSING_INPUT
            seen = wait_problem(sub, u, "panda_joint5", "fault bits 0x40")
            check(any("fault bits 0x40" in x for x in seen), "panda_joint5: the axis error word reported (%s)" % sorted(seen))
            u2 = time.time() * 1e6
            rig.axes[4].error = 0
            fault_then_recovery(sub, u, "panda_joint5", "fault bits", timeout=60, t_back=u2)
        u = sub.last_status().utime
        note("the ATI reports supply too high (status bit 4)")
        rig.ati.status = 0x8010
        seen = wait_problem(sub, u, "base_ft", "fault bits 0x10")
        check(any("fault bits 0x10" in x for x in seen), "base_ft: the ATI's status bits reported (%s)" % sorted(seen))
        u2 = time.time() * 1e6
        rig.ati.status = 0
        fault_then_recovery(sub, u, "base_ft", "fault bits", timeout=60, t_back=u2)
        if rig.rft:
            u = sub.last_status().utime
            note("the RFT reports an overload on Fz")
            rig.rft.overload = 0x04
            seen = wait_problem(sub, u, "ee_ft", "fault bits 0x04")
            check(any("fault bits 0x04" in x for x in seen), "ee_ft: the RFT's overload bits reported (%s)" % sorted(seen))
            u2 = time.time() * 1e6
            rig.rft.overload = 0
            fault_then_recovery(sub, u, "ee_ft", "fault bits", timeout=60, t_back=u2)
        # Silence: a drive that stops answering the SYNC without rebooting.
        u = sub.last_status().utime
        note("panda_joint6 falls silent")
        dev6 = rig.drives[5] if rig.drives else rig.axes[5]
        dev6.power_off()
        seen = wait_problem(sub, u, "panda_joint6", "stale")
        check("stale" in seen, "panda_joint6: its silence detected (%s)" % sorted(seen))
        dev6.power_on()
        fault_then_recovery(sub, u, "panda_joint6", "stale", timeout=60, t_back=time.time() * 1e6)
        s = sub.last_status()
        print("torn samples: joints %s, sensors %s; boot-ups: joints %s" %
              (list(s.joint_torn), list(s.sensor_torn), list(s.joint_boots)))
        rc, err = stop_daemon(p, d)
        p = None
        check(rc == 0, "contactd exits 0 (got %s)" % rc)
    finally:
        if p is not None:
            stop_daemon(p, d)
        if master:
            out = master.stop()
            print("master:\n  " + out.strip().replace("\n", "\n  "))
        sub.close()
        rig.close()
        shutil.rmtree(d, ignore_errors=True)


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else ""
    if mode not in ("cots", "passive", "odrive"):
        sys.exit("usage: daemon_devices.py cots|passive|odrive")
    mode_run(mode)
    print("devices %s: %d passed, %d failed" % (mode, PASSES[0], len(FAILS)))
    sys.exit(1 if FAILS else 0)


if __name__ == "__main__":
    main()
