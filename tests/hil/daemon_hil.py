#!/usr/bin/env python3
"""HIL driver for the daemon (tests/hil/t_daemon_*.sh), run inside the CAN bed
(vcan0..vcan3 up, loopback multicast, LCM_DEFAULT_URL with ttl=0, cwd = repo).

It starts contactd live on the rig's buses with a notify socket of its own,
subscribes to every contactd channel, drives the buses (scenario replay, faults)
and checks what the daemon published against the simulator's ground truth and
against the counts the tools report (replayer --json, cangen -n).

  daemon_hil.py live      scenario replayed live: residuals vs truth, readiness,
                          watchdog, final status
  daemon_hil.py faults    sensor silent, bus down/up, malformed frames, flood
  daemon_hil.py multi     structure + handle + tool contacts at once, replayed live
  daemon_hil.py nosub     no subscriber while running: nothing lost, nothing blocked
  daemon_hil.py e2e [OUT] end-to-end latency, frame receive -> contact message (benchmark)
"""
import re
import json, os, signal, socket, subprocess, sys, tempfile, threading, time

sys.path.insert(0, "build/gen/python")
import lcm  # noqa: E402
from contactd import residual_t, status_t, contacts_t, contact_t, ack_t  # noqa: E402

URL = os.environ.get("LCM_DEFAULT_URL", "")
if "ttl=0" not in URL:
    sys.exit("LCM_DEFAULT_URL must carry ttl=0, got %r" % URL)
BIN = "build/bin"
FAILS = []


T0 = time.monotonic()


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        FAILS.append(what)


class Sub:
    """Collects every contactd message (residuals reduced to what the checks need)."""

    def __init__(self):
        self.lc = lcm.LCM(URL)
        self.res, self.status, self.contacts, self.acks = [], [], [], []
        self.contacts_rx = []
        self.lc.subscribe("CONTACTD_RESIDUAL", self.on_res)
        self.lc.subscribe("CONTACTD_STATUS", self.on_status)
        self.lc.subscribe("CONTACTD_CONTACTS", self.on_contacts)
        self.lc.subscribe("CONTACTD_ACK", self.on_ack)
        self.stop = False
        self.th = threading.Thread(target=self.run, daemon=True)
        self.th.start()

    def run(self):
        # After close(): keep handling until 0.5 s pass without a message, so a
        # backlog in the socket is read to the end.
        while True:
            got = self.lc.handle_timeout(500 if self.stop else 50)
            if self.stop and got == 0:
                break

    def on_res(self, ch, data):
        m = residual_t.decode(data)
        self.res.append((m.utime, m.tick, m.state, list(m.joint_residual),
                         [list(r) for r in m.residual_sensor], list(m.sensor_valid), list(m.q),
                         list(m.sensor_age_us), time.time_ns() // 1000))

    def on_status(self, ch, data):
        self.status.append(status_t.decode(data))

    def on_contacts(self, ch, data):
        m = contacts_t.decode(data)
        self.contacts.append(m)
        self.contacts_rx.append((m.tick, m.utime, m.ncontacts, time.time_ns() // 1000))

    def on_ack(self, ch, data):
        self.acks.append(ack_t.decode(data))

    def close(self):
        self.stop = True
        self.th.join()


class Notify:
    """A notify socket like systemd's: records every datagram with its time."""

    def __init__(self, d):
        self.path = os.path.join(d, "notify.sock")
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.s.bind(self.path)
        self.s.settimeout(0.1)
        self.msgs = []
        self.stop = False
        self.th = threading.Thread(target=self.run, daemon=True)
        self.th.start()

    def run(self):
        while not self.stop:
            try:
                self.msgs.append((time.monotonic(), self.s.recv(4096).decode()))
            except socket.timeout:
                pass

    def wait_for(self, text, timeout):
        t = time.monotonic() + timeout
        while time.monotonic() < t:
            if any(text in m for _, m in self.msgs):
                return True
            time.sleep(0.02)
        return False

    def close(self):
        self.stop = True
        self.th.join()


def bed_config(d, timebase="loop"):
    """The rig's configuration with sample ages the test bed can honour.

    Inside the user-mode kernel the loop and the replayer wake up with
    millisecond jitter (timing belongs to the host), so the rig's
    375 us limit would flag healthy buses as stale (stalls of 20-50 ms are
    common, and of more than 100 ms were seen); 250 ms keeps the health logic
    under test while the faults injected below (a bus silent for 500 ms of log
    time, a bus down for 800 ms) are still caught."""
    path = os.path.join(d, "rig.yaml")
    with open("config/rig.yaml") as f, open(path, "w") as g:
        for line in f:
            line = line.replace("max_age_us: 375", "max_age_us: 250000")
            # Every 8th tick's residuals (1 kHz): LCM syscalls are costly in the bed.
            line = line.replace("residual_decimation: 1 ", "residual_decimation: 8 ")
            # The bed's kernel is uniprocessor and its system calls slow: a
            # SCHED_FIFO loop there would starve the replayer and the subscriber.
            line = line.replace("priority: 80 ", "priority: 0 ")
            line = line.replace("timebase: loop ", "timebase: %s " % timebase)
            # The loop's millisecond jitter here is noise a 1500/s detection
            # residual follows (the rig's detector is tuned for the host's
            # timing): the bed detects on the identification residuals.
            line = line.replace("  detect_gain: 1500", "  detect_gain: 50")
            # Its stalls of tens of milliseconds leave artifacts of several N
            # in the residuals, most in the base segment's (the whole arm's
            # momentum); the rig's levels are tuned for a host's timing
            # (docs/tuning.md): the bed's are twice theirs, the base's 2.5
            # times (20 N, as before they were tuned).
            k = 2.5 if line.lstrip().startswith("base_ft: {") else 2.0
            if line.lstrip().startswith(("base_ft: {", "ui_ft: {", "ee_ft: {")):
                line = re.sub(r"\b(force_on|force_off|moment_on|moment_off): ([0-9.]+)",
                              lambda m: "%s: %g" % (m.group(1), k * float(m.group(2))), line)
            # Signed outputs, as on a cell: a key pair of the run's own
            # (supervisors get out.key.pub, bed_public_key).
            if line == "  network: false\n":
                line += "  sign_key: out.key\n  public_key: out.key.pub\n"
            g.write(line)
    key = os.path.join(d, "out.key")
    if not os.path.exists(key):
        subprocess.run([BIN + "/contactd-keygen", key], check=True, capture_output=True)
    for n in ("rig.urdf", "rig.dbc"):
        if not os.path.lexists(os.path.join(d, n)):
            os.symlink(os.path.abspath("config/" + n), os.path.join(d, n))
    return path


def bed_public_key(d):
    """The public key of the bed configuration's signed outputs."""
    return os.path.join(d, "out.key.pub")


def start_daemon(d, notify=None, config=None, timebase="loop"):
    config = config or bed_config(d, timebase)
    env = dict(os.environ)
    if notify:
        env["NOTIFY_SOCKET"] = notify.path
        env["WATCHDOG_USEC"] = "400000"
    err = open(os.path.join(d, "contactd.err"), "w")
    # WATCHDOG_PID is left unset: sd_watchdog_enabled then accepts the child.
    return subprocess.Popen([BIN + "/contactd", "--config", config], stderr=err, env=env)


def stop_daemon(p, d):
    print("[%.1f s] stopping contactd" % (time.monotonic() - T0), flush=True)
    t = time.monotonic()
    p.send_signal(signal.SIGTERM)
    try:
        rc = p.wait(timeout=15)
        print("contactd stopped %.3f s after SIGTERM (bed timing)" % (time.monotonic() - t))
    except subprocess.TimeoutExpired:
        # Say where it hangs before killing it.
        try:
            subprocess.run(["gdb", "-p", str(p.pid), "-batch", "-ex", "thread apply all bt"],
                           stdout=open(os.path.join(d, "hang.txt"), "w"), stderr=subprocess.STDOUT)
            print(open(os.path.join(d, "hang.txt")).read()[-6000:])
        except OSError:
            print("contactd hangs on SIGTERM (install gdb to see where)")
        p.kill()
        rc = "killed"
    err = open(os.path.join(d, "contactd.err")).read()
    print("contactd stderr:\n  " + err.strip().replace("\n", "\n  "))
    return rc, err


def scenario(name, d):
    """The simulator's scenario, generated once per build (kept under build/)."""
    out = os.path.join("build/hil-daemon", name)
    src = "tests/scenarios/%s.yaml" % name
    stamp = os.path.join(out, "truth.jsonl")
    newest = max(os.path.getmtime(f) for f in (src, BIN + "/contactd-sim", "config/rig.yaml"))
    if not os.path.exists(stamp) or os.path.getmtime(stamp) < newest:
        t = time.monotonic()
        # The low-noise profile the tolerances below were set for (as
        # check_replay.py's); the realistic one is measured by make paper.
        subprocess.run([BIN + "/contactd-sim", src, "--noise", "tests/scenarios/noise/low.yaml", "--out", out,
                        "--no-samples"], check=True, stdout=subprocess.DEVNULL)
        print("scenario %s generated in %.1f s" % (name, time.monotonic() - t))
    return out


def replay(log, d, tag, speed=1.0):
    print("[%.1f s] replaying %s" % (time.monotonic() - T0, log), flush=True)
    js = os.path.join(d, tag + ".json")
    subprocess.run([BIN + "/contactd-replay", log, "vcan0=vcan0", "vcan1=vcan1", "vcan2=vcan2",
                    "vcan3=vcan3", "--json", js, "--quiet", "--speed", "%g" % speed], check=True)
    return json.load(open(js))


def sent_per_iface(rj):
    out = {}
    for i in rj["buses"]:
        out[i["iface"]] = out.get(i["iface"], 0) + i["sent"]
    return out


def wait_running(sub, timeout=10):
    t = time.monotonic() + timeout
    while time.monotonic() < t:
        if sub.status:
            return True
        time.sleep(0.05)
    return False


def final_status(sub):
    fin = [s for s in sub.status if s.state == status_t.STATE_STOPPED]
    return fin[-1] if fin else None


def transitions(sub):
    return [(s.tick, s.state_name, s.cause) for s in sub.status if s.is_transition or
            s.transition_tick == s.tick - 1]


def states_seen(sub):
    seen = []
    for s in sub.status:
        if not seen or seen[-1][0] != s.state_name or seen[-1][1] != s.cause:
            seen.append((s.state_name, s.cause))
    return seen


# ---------------------------------------------------------------------------

def plateau(vals):
    vals = sorted(vals)
    return vals[len(vals) // 2] if vals else float("nan")


def mode_live(d):
    sc = scenario("contact_ee", d)
    truth = [json.loads(l) for l in open(os.path.join(sc, "truth.jsonl"))]
    sub = Sub()
    nt = Notify(d)
    p = start_daemon(d, nt)
    check(nt.wait_for("READY=1", 15), "READY=1 received on the notify socket")
    check(wait_running(sub), "status messages arrive before the replay")
    rj = replay(os.path.join(sc, "can.log"), d, "replay")
    time.sleep(0.5)
    rc, err = stop_daemon(p, d)
    sub.close()
    nt.close()
    check(rc == 0, "contactd exits 0 on SIGTERM (got %s)" % rc)
    pings = [t for t, m in nt.msgs if "WATCHDOG=1" in m]
    check(len(pings) >= 3, "watchdog fed while the loop runs (%d pings)" % len(pings))
    check(any("STOPPING=1" in m for _, m in nt.msgs), "STOPPING=1 sent on shutdown")
    fin = final_status(sub)
    check(fin is not None and fin.cause == "shutdown", "final STOPPED status with cause 'shutdown'")
    if fin is None:
        return
    seen = states_seen(sub)
    print("states:", seen)
    names = [s for s, _ in seen]
    check("RUNNING" in names, "the daemon reached RUNNING with the scenario's data")
    # After the log ends the joints fall silent: FAULT, with the joint named.
    check(any(s == "FAULT" and "stale" in c and "panda_joint" in c for s, c in seen),
          "FAULT with a stale joint named once the replay stops")
    sent = sent_per_iface(rj)
    frames = dict(zip(fin.bus_names, fin.bus_frames))
    drops = dict(zip(fin.bus_names, fin.bus_drops))
    for b, iface in zip(fin.bus_names, ["vcan0", "vcan1", "vcan2", "vcan3"]):
        check(frames[b] + drops[b] == sent.get(iface, -1),
              "bus %s: frames %d + kernel drops %d == frames the replayer sent %d" %
              (b, frames[b], drops[b], sent.get(iface, -1)))
    check(fin.ring_drops == 0, "no record lost between loop and LCM thread (%d)" % fin.ring_drops)
    check(fin.publish_errors == 0, "no publish error (%d)" % fin.publish_errors)
    print("loop: overruns %d, wake p50 %d ns p99 %d ns max %d ns (UML timing, not host figures)" %
          (fin.overruns, fin.wake_p50_ns, fin.wake_p99_ns, fin.wake_max_ns))
    # Residuals against ground truth: the contact plateau of the flange sensor and
    # of the joint residuals, and the free phases. (Live ticks are not aligned with
    # the log's ticks, so the comparison is over the phases, not per tick.)
    tr_on = [t for t in truth if t["contacts"]]
    ee_true = tr_on[len(tr_on) // 2]["sensors"]["ee_ft"]["ext"]
    tau_true = tr_on[len(tr_on) // 2]["tau_ext"]
    running = [r for r in sub.res if r[2] == status_t.STATE_RUNNING and r[5][2]]
    # The bed's kernel runs the loop far below 8 kHz (it is the host's figure that
    # counts); every message still carries a correct residual for its tick.
    check(len(running) > 200, "residuals published while RUNNING (%d messages)" % len(running))
    fmag = lambda r: (r[4][2][0] ** 2 + r[4][2][1] ** 2 + r[4][2][2] ** 2) ** 0.5
    ftrue = sum(x * x for x in ee_true[:3]) ** 0.5
    on = [r for r in running if fmag(r) > 0.9 * ftrue]
    off = [r for r in running if fmag(r) < 0.1 * ftrue]
    check(len(on) > 30, "contact phase seen in the residuals (%d messages)" % len(on))
    check(len(off) > 30, "free phases seen in the residuals (%d messages)" % len(off))
    for k in range(6):
        est = plateau([r[4][2][k] for r in on])
        check(abs(est - ee_true[k]) < (0.2 if k < 3 else 0.03),
              "ee_ft residual[%d] during contact %.3f vs truth %.3f" % (k, est, ee_true[k]))
    for j in range(7):
        est = plateau([r[3][j] for r in on])
        check(abs(est - tau_true[j]) < 0.25,
              "joint %d residual during contact %.3f vs truth tau_ext %.3f" % (j + 1, est, tau_true[j]))
    base_off = max(abs(r[4][0][k]) for r in off for k in range(3))
    print("free phase: max |base_ft force residual| %.3f N" % base_off)
    # Contacts: the flange contact found, on the right link, at the true point,
    # and released (an empty message) after it ends.
    tc = tr_on[len(tr_on) // 2]["contacts"][0]
    pts = [k.point_base for m in sub.contacts for k in m.contacts
           if k.segment == tc["segment"] and k.link == tc["link"] and k.flags & 1]
    check(len(pts) > 30, "contacts on %s / %s localized (%d messages)" % (tc["segment"], tc["link"], len(pts)))
    others = [k.segment for m in sub.contacts for k in m.contacts if k.segment != tc["segment"]]
    check(not others, "no contact on another segment (%d)" % len(others))
    if pts:
        med = [plateau([p[i] for p in pts]) for i in range(3)]
        err = sum((med[i] - tc["point_base"][i]) ** 2 for i in range(3)) ** 0.5
        check(err < 0.005, "contact point %.1f mm from the truth" % (err * 1e3))
    seen_on = False
    released = False
    for m in sub.contacts:
        seen_on = seen_on or m.ncontacts > 0
        released = released or (seen_on and m.ncontacts == 0)
    check(released, "an empty contacts message marks the release")


def drop_window(src, dst, iface, t_from, t_to):
    t0 = None
    with open(src) as f, open(dst, "w") as g:
        for line in f:
            t = float(line[1:line.index(")")])
            if t0 is None:
                t0 = t
            if line.split()[1] == iface and t_from <= t - t0 < t_to:
                continue
            g.write(line)


def mode_faults(d):
    sc = scenario("contact_ee", d)
    log = os.path.join(d, "silent.log")
    drop_window(os.path.join(sc, "can.log"), log, "vcan3", 0.20, 0.70)
    sub = Sub()
    nt = Notify(d)
    p = start_daemon(d, nt)
    check(nt.wait_for("READY=1", 15), "READY=1 (buses open) before the replay")
    check(wait_running(sub), "status messages arrive")
    rp = subprocess.Popen([BIN + "/contactd-replay", log, "vcan0=vcan0", "vcan1=vcan1",
                           "vcan2=vcan2", "vcan3=vcan3", "--json", os.path.join(d, "r.json"), "--quiet"])
    time.sleep(0.9)
    # Malformed frames: classic 4-byte and truncated FD frames with the hub ids.
    for _ in range(5):
        subprocess.run(["cansend", "vcan0", "100#DEADBEEF"], check=True)
    for _ in range(3):
        subprocess.run(["cansend", "vcan3", "130##1" + "00" * 16], check=True)
    # A flood the kernel filter must keep out, and one it lets in (wrong length).
    subprocess.run(["cangen", "vcan0", "-I", "555", "-L", "8", "-g", "0", "-n", "3000"], check=True)
    subprocess.run(["cangen", "vcan2", "-I", "120", "-L", "8", "-g", "0", "-n", "2000"], check=True)
    # Bus down and up while the replay keeps sending.
    subprocess.run(["ip", "link", "set", "vcan1", "down"], check=True)
    time.sleep(0.8)
    subprocess.run(["ip", "link", "set", "vcan1", "up"], check=True)
    rp.wait()
    time.sleep(0.5)
    rc, err = stop_daemon(p, d)
    sub.close()
    nt.close()    # read until the end: a full notify socket would block sd_notify
    check(rc == 0, "contactd exits 0 (got %s)" % rc)
    fin = final_status(sub)
    check(fin is not None, "final status received")
    if fin is None:
        return
    seen = states_seen(sub)
    print("states:", seen)
    # vcan3 carries ui_ft and ee_ft. If the bed's jitter puts the daemon in
    # FAULT meanwhile (a joint bus late), DEGRADED follows on leaving FAULT with
    # the sensor named "not valid" instead of "stale": either names it.
    check(any(s == "DEGRADED" and ("sensor ui_ft" in c or "sensor ee_ft" in c) for s, c in seen),
          "DEGRADED naming a sensor of vcan3 while vcan3 is silent")
    i = next((k for k, (s, c) in enumerate(seen) if s == "DEGRADED"), None)
    check(i is not None and any(s == "RUNNING" and ("valid again" in c or c.endswith("observer reset"))
                                for s, c in seen[i:]),
          "back to RUNNING once the sensors settled")
    check(any(s == "FAULT" and ("panda_joint2" in c) for s, c in seen),
          "FAULT naming panda_joint2 while vcan1 is down")
    check(any(s in ("RUNNING", "DEGRADED") and "joint data fresh again" in c for s, c in seen),
          "recovered from FAULT with an observer reset after vcan1 came back")
    states_can1 = set(st.bus_state[1] for st in sub.status)
    print("can1 states seen:", states_can1)
    check("down" in states_can1 and fin.bus_state[1] == "error-active",
          "can1 reported down while it was, and error-active again after the reopen")
    bad = dict(zip(fin.bus_names, fin.bus_bad_frames))
    frames = dict(zip(fin.bus_names, fin.bus_frames))
    drops = dict(zip(fin.bus_names, fin.bus_drops))
    check(bad["can0"] == 5, "5 malformed frames on can0 counted (%d); the 0x555 flood filtered out" % bad["can0"])
    check(bad["can3"] == 3, "3 truncated FD frames on can3 counted (%d)" % bad["can3"])
    check(bad["can2"] + drops["can2"] >= 2000 and bad["can2"] <= 2000,
          "cangen flood on can2: bad %d + drops %d accounts for 2000 frames" % (bad["can2"], drops["can2"]))
    sent = sent_per_iface(json.load(open(os.path.join(d, "r.json"))))
    for b, iface, extra in (("can0", "vcan0", 5), ("can2", "vcan2", 2000), ("can3", "vcan3", 3)):
        check(frames[b] + drops[b] == sent[iface] + extra,
              "%s: frames %d + drops %d == replayed %d + injected %d" %
              (b, frames[b], drops[b], sent[iface], extra))
    # Behaviour, not rate: the user-mode kernel runs the loop well below
    # 8 kHz, so what counts is that the tick advanced between every two
    # periodic status messages (no stall) across all the faults.
    ticks = [s.tick for s in sub.status]
    periodic = [s.tick for s in sub.status if not s.is_transition]
    check(all(b >= a for a, b in zip(ticks, ticks[1:])) and len(periodic) >= 5 and
          all(b > a for a, b in zip(periodic, periodic[1:])),
          "the loop kept ticking through all of it (%d ticks, %d periodic status messages, each later than the last)"
          % (ticks[-1], len(periodic)))
    check(fin.ring_drops == 0 and fin.publish_errors == 0, "nothing lost on the way out")


def mode_nosub(d):
    sc = scenario("contact_ee", d)
    nt = Notify(d)
    p = start_daemon(d, nt)
    check(nt.wait_for("READY=1", 15), "READY=1 (buses open) before the replay")
    rj = replay(os.path.join(sc, "can.log"), d, "replay")
    sub = Sub()
    time.sleep(0.5)
    rc, err = stop_daemon(p, d)
    sub.close()
    check(rc == 0, "contactd exits 0 (got %s)" % rc)
    fin = final_status(sub)
    check(fin is not None, "final status received by a late subscriber")
    if fin is None:
        return
    check(fin.ring_drops == 0, "no record dropped without subscribers (%d)" % fin.ring_drops)
    check(fin.publish_errors == 0, "publishing to nobody is not an error (%d)" % fin.publish_errors)
    sent = sent_per_iface(rj)
    total = sum(sent.values())
    check(sum(fin.bus_frames) + sum(fin.bus_drops) == total,
          "every replayed frame accounted for (%d + %d of %d)" % (sum(fin.bus_frames), sum(fin.bus_drops), total))
    check(fin.tick > 1000, "the loop kept running without subscribers (%d ticks)" % fin.tick)
    nt.close()


def mode_multi(d):
    """Three simultaneous contacts (structure, handle, tool) replayed live: each
    segment's contact found on the true link at the true point.

    The bed cannot send the rig's 32,000 frames a second: its replayer falls
    seconds behind the log on a loaded host and delivers the motion at a
    fraction of its speed, in bursts. Timed by its own ticks (timebase loop)
    the daemon then sees a slower robot than the one that moved, and the
    base segment, which carries the whole arm's momentum, takes its rate of
    change as a contact: 5-8 N, points on links 4 and 5 (docs/devices.md).
    The rig's hubs count their cycles, so this run times the steps by their
    counters (timebase counters, as a robot whose frames arrive late would be
    configured), and the replay runs at a quarter of the log's speed so that
    a step spans few samples. No frame is lost in the bed (checked below),
    so the counter's 32 ms wrap is never in doubt."""
    sc = scenario("multi_contact", d)
    truth = [json.loads(l) for l in open(os.path.join(sc, "truth.jsonl"))]
    sub = Sub()
    nt = Notify(d)
    p = start_daemon(d, nt, timebase="counters")
    check(nt.wait_for("READY=1", 15), "READY=1 received on the notify socket")
    rj = replay(os.path.join(sc, "can.log"), d, "replay", speed=0.25)
    print("replayer behind the log: p50 %.0f us, p99 %.0f us, max %.0f us" %
          (rj["late_p50_us"], rj["late_p99_us"], rj["late_max_us"]))
    time.sleep(0.5)
    rc, err = stop_daemon(p, d)
    sub.close()
    nt.close()
    check(rc == 0, "contactd exits 0 on SIGTERM (got %s)" % rc)
    fin = final_status(sub)
    check(fin is not None and fin.ring_drops == 0 and fin.publish_errors == 0,
          "final status, nothing lost")
    if fin is not None:
        sent = sent_per_iface(rj)
        check(sum(fin.bus_frames) + sum(fin.bus_drops) == sum(sent.values()),
              "every replayed frame accounted for")
    # Truth: each segment's contact point at the middle of the time all three touch.
    both = [t for t in truth if len(t["contacts"]) == 3]
    check(len(both) > 1000, "the scenario has three contacts at once (%d ticks)" % len(both))
    mid = both[len(both) // 2]
    tol = {"base_ft": 0.010, "ui_ft": 0.005, "ee_ft": 0.005}   # as in check_replay.py
    # The same log through the same code offline, on the host: what the
    # daemon finds when every sample arrives in its tick.
    off_out = os.path.join(d, "multi_offline.jsonl")
    subprocess.run([BIN + "/contactd", "--quiet", "--config", "config/rig.yaml", "--replay",
                    os.path.join(sc, "can.log"), "--output", off_out, "--streams", "contacts"], check=True)
    off = [json.loads(l) for l in open(off_out)]
    off3 = [r["contacts"] for r in off if r.get("type") == "contacts" and len(r["contacts"]) == 3]
    # Each step once: with rt.timebase counters a tick without a new joint
    # sample repeats the last step's output (bit for bit), as many times as
    # the bed's replayer was slow then; a phase would weigh by the bed's
    # wall time, not by the log's.
    three, last = [], None
    for m in sub.contacts:
        key = tuple((k.segment, k.link, k.flags, tuple(k.force_base), tuple(k.point_base)) for k in m.contacts)
        if m.ncontacts == 3 and key != last:
            three.append(m)
        last = key
    held = sum(1 for m in sub.contacts if m.ncontacts == 3) - len(three)
    check(len(three) > 30, "steps with three contacts at once (%d; %d messages repeated a held step)" %
          (len(three), held))
    # A contact reported while its force is below what a line of action
    # needs (a push ramping up, declared by the fast detector, or ramping
    # down before its release) or before its estimate settled carries no
    # point by design: allowed at the start and the end of the three-contact
    # span, never in between. How many steps those ramps take depends on the
    # bed (a step after a burst spans several samples, and the detection
    # filters run per step), so they are counted, not bounded.
    no_point = contact_t.FLAG_NO_FORCE | contact_t.FLAG_SETTLING
    for want in mid["contacts"]:
        seg = want["segment"]
        mine = [k for m in three for k in m.contacts if k.segment == seg]
        wait = [not k.flags & contact_t.FLAG_LOCALIZED and bool(k.flags & no_point) for k in mine]
        lead = next((i for i, w in enumerate(wait) if not w), len(wait))
        tail = next((i for i, w in enumerate(reversed(wait)) if not w), 0) if lead < len(wait) else 0
        inner = mine[lead:len(mine) - tail]
        pts = [k.point_base for k in inner if k.link == want["link"] and k.flags & contact_t.FLAG_LOCALIZED]
        others = {}
        for k in inner:
            if not (k.link == want["link"] and k.flags & contact_t.FLAG_LOCALIZED):
                others[(k.link, k.flags)] = others.get((k.link, k.flags), 0) + 1
        check(len(pts) == len(inner) and len(inner) > 0.5 * len(mine),
              "%s: localized on %s in %d of %d steps between %d without a point yet at the start and %d at "
              "the end (force too small for a line, or settling), others %s" %
              (seg, want["link"], len(pts), len(inner), lead, tail, others))
        opts = [k["point_base"] for cs in off3 for k in cs
                if k["segment"] == seg and k["link"] == want["link"] and "localized" in k["flags"]]
        check(len(opts) > 0.9 * len(off3) > 0, "%s offline: localized on %s in %d of %d messages" %
              (seg, want["link"], len(opts), len(off3)))
        if pts and opts:
            med = [plateau([q[i] for q in pts]) for i in range(3)]
            omed = [plateau([q[i] for q in opts]) for i in range(3)]
            err = sum((med[i] - want["point_base"][i]) ** 2 for i in range(3)) ** 0.5
            oerr = sum((omed[i] - want["point_base"][i]) ** 2 for i in range(3)) ** 0.5
            dlo = sum((med[i] - omed[i]) ** 2 for i in range(3)) ** 0.5
            # Against the truth offline (as check_replay.py); live against
            # that offline result (0.1-0.3 mm apart under two CPU hogs).
            check(oerr < tol[seg], "%s offline: contact point %.1f mm from the truth" % (seg, oerr * 1e3))
            check(dlo < tol[seg], "%s: live contact point %.1f mm from the offline one (%.1f mm from the truth)" %
                  (seg, dlo * 1e3, err * 1e3))


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))] if v else float("nan")


def mode_e2e(d):
    """End-to-end latency: a frame's kernel receive time to the contact message
    at a subscriber = (subscriber receive - message utime) + the age at that tick
    of the newest flange-sensor frame (residual_t.sensor_age_us of the same tick;
    utime is the tick time in the clock of the kernel's receive stamps)."""
    out = sys.argv[2] if len(sys.argv) > 2 else None
    sc = scenario("contact_ee", d)
    sub = Sub()
    nt = Notify(d)
    p = start_daemon(d, nt)
    check(nt.wait_for("READY=1", 15), "READY=1")
    replay(os.path.join(sc, "can.log"), d, "replay")
    time.sleep(0.3)
    stop_daemon(p, d)
    sub.close()
    nt.close()
    age = {r[1]: r[7][2] for r in sub.res}
    print("%d residual and %d contacts messages" % (len(sub.res), len(sub.contacts)))
    pub = [rx - ut for tick, ut, n, rx in sub.contacts_rx if n]
    e2e = [rx - ut + age[tick] for tick, ut, n, rx in sub.contacts_rx if n and tick in age]
    check(len(e2e) > 20, "contact messages joined with their tick's frame age (%d)" % len(e2e))
    res = {"where": "user-mode Linux vcan bed (not host timing)", "samples": len(e2e),
           "e2e_p50_us": pct(e2e, 0.5), "e2e_p99_us": pct(e2e, 0.99), "e2e_max_us": max(e2e or [0]),
           "tick_to_subscriber_p50_us": pct(pub, 0.5), "tick_to_subscriber_p99_us": pct(pub, 0.99)}
    print("end-to-end (kernel rx of the frame -> contact message at a subscriber), %d samples, "
          "in the bed: p50 %.0f us, p99 %.0f us, max %.0f us; tick -> subscriber p50 %.0f us, p99 %.0f us" %
          (len(e2e), res["e2e_p50_us"], res["e2e_p99_us"], res["e2e_max_us"],
           res["tick_to_subscriber_p50_us"], res["tick_to_subscriber_p99_us"]))
    if out:
        json.dump(res, open(out, "w"))


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else ""
    fn = {"live": mode_live, "multi": mode_multi, "faults": mode_faults, "nosub": mode_nosub,
          "e2e": mode_e2e}.get(mode)
    if not fn:
        sys.exit(__doc__)
    with tempfile.TemporaryDirectory(prefix="cdd-hil-") as d:
        fn(d)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
