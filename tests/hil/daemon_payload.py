#!/usr/bin/env python3
"""HIL check of payloads at run time on a live daemon in the CAN bed (tests/hil/test_daemon_payload.sh):
the grasp scenario (tests/scenarios/grasp.yaml: a 2 kg part taken at 1.0 s of
log time, let go at 4.6 s) put on the buses by the replayer while an example
supervisor, C and then Python, acts as the cell controller: the gripper
events "grasp part_2kg" and "release" reach its stdin at those log times and
it sends the signed set_payload / clear_payload. Checked live: both acks with
the values applied, status_t's payload and source while the part is held and
none after, the monitor showing it, and the tool's residual while the part is
held below half the part's 20 N (the model has it).

How well the model has it is not judged live. The bed cannot keep a log's
pace: its loop runs at a few hundred to a few thousand ticks a second
against the log's 8000, each tick stepping the observer over milliseconds
with the one sample it has, and the tool's residual then reads about 3 N
(3.2 N on an idle host) where an 8 kHz loop reads 0.03 N: that measures the
bed's CPU, not the daemon. So the accuracy is judged on the same log at the
sender's timing: `contactd --replay` of it with the same set_payload and
clear_payload at the same log times (--commands), through the same loop and
command layer; the tool's residual while the part is held (0.3 s to 1.95 s
after the grasp: the model has settled, the push on the hand comes at 2.0 s)
must stay below 0.5 N (median) and 5 N (max), and above 10 N without the
commands (the negative control).
"""
import json, os, subprocess, sys, tempfile, time

sys.path.insert(0, "build/gen/python")
sys.path.insert(0, "tests/hil")
import daemon_hil as dh  # noqa: E402
from contactd import status_t  # noqa: E402

URL = dh.URL
BIN = "build/bin"
KEY = "5e" * 32
check = dh.check


def configure(d):
    path = dh.bed_config(d)
    key = os.path.join(d, "cmd.key")
    with open(key, "w") as f:
        f.write(KEY + "\n")
    os.chmod(key, 0o600)
    text = open(path).read().replace("  enabled: false\n", "  enabled: true\n  key_file: cmd.key\n")
    # This test is about payloads, not staleness (t_daemon_faults.sh is):
    # a loaded bed stalls the replayer and the loop for over the bed's 250 ms
    # sample-age limit, and a FAULT then would leave no residual to judge.
    text = text.replace("max_age_us: 250000", "max_age_us: 1000000")
    with open(path, "w") as f:
        f.write(text)
    return path, key


def split(log, d, at):
    """The candump log cut at the given times (s from its first frame)."""
    outs = [open(os.path.join(d, "part%d.log" % i), "w") for i in range(len(at) + 1)]
    t0 = None
    with open(log) as f:
        for line in f:
            t = float(line[1:line.index(")")])
            t0 = t if t0 is None else t0
            outs[sum(t - t0 >= x - 1e-7 for x in at)].write(line)
    for o in outs:
        o.close()
    return [o.name for o in outs]


def run(d, cfg, key, sc, kind):
    sub = dh.Sub()
    p = dh.start_daemon(d, None, cfg)
    check(dh.wait_running(sub), "%s: status messages arrive before the replay" % kind)
    cmd = ([BIN + "/contactd-supervisor-example"] if kind == "C" else
           [sys.executable, "tools/examples/supervisor.py"])
    out = open(os.path.join(d, "sup-%s.out" % kind), "w")
    sup = subprocess.Popen(cmd + ["--url", URL, "--key", key, "--pubkey", dh.bed_public_key(d), "--client",
                                  "cell-" + kind, "--heartbeat-ms", "600000"], stdin=subprocess.PIPE, stdout=out, stderr=subprocess.STDOUT, text=True)
    time.sleep(1.0)
    # The bed cannot keep a log's pace (its loop runs far below 8 kHz and the
    # replayer with it), so wall time says nothing of log time: the log is
    # played in three parts, and the cell program's gripper events are sent
    # between them, when the part is taken (log 1.0 s) and let go (4.6 s).
    meta = json.load(open(os.path.join(sc, "meta.json")))
    part = meta["grasps"][0]
    # The held-part span is a part of its own (see the top).
    held_span = (part["attach"] + 0.3, part["attach"] + 1.95)
    parts = split(os.path.join(sc, "can.log"), d, [part["attach"], held_span[0], held_span[1], part["release"]])

    def observing():
        live = [s for s in sub.status if s.state != status_t.STATE_STOPPED]
        return live and live[-1].state in (status_t.STATE_RUNNING, status_t.STATE_DEGRADED)

    def event(line, command):
        # A cell controller waits for the daemon to observe, sends, and waits
        # for the ack before the robot moves on.
        t = time.monotonic() + 10
        while not observing() and time.monotonic() < t:
            time.sleep(0.01)
        n = len([a for a in sub.acks if a.command == command])
        sup.stdin.write(line + "\n")
        sup.stdin.flush()
        while len([a for a in sub.acks if a.command == command]) == n and time.monotonic() < t:
            time.sleep(0.01)

    dh.replay(parts[0], d, "replay-%s-0" % kind)
    event("grasp part_2kg", "set_payload")
    dh.replay(parts[1], d, "replay-%s-1" % kind)
    # The daemon's utime is its tick time on this host's clock: the ticks
    # between these two instants saw only the held span's frames.
    held_from = time.time_ns() // 1000
    dh.replay(parts[2], d, "replay-%s-2" % kind)
    held_to = time.time_ns() // 1000
    dh.replay(parts[3], d, "replay-%s-3" % kind)
    event("release", "clear_payload")
    dh.replay(parts[4], d, "replay-%s-4" % kind)
    time.sleep(1.0)
    mon = subprocess.run([BIN + "/contactd-monitor", "--url", URL, "--once", "--timeout", "10"],
                         capture_output=True, text=True)
    sup.terminate()
    sup.wait(timeout=10)
    out.close()
    dh.stop_daemon(p, d)
    sub.close()
    text = open(os.path.join(d, "sup-%s.out" % kind)).read()
    print("%s supervisor:\n  %s" % (kind, text.strip().replace("\n", "\n  ")))
    check("payload ok: set_payload part_2kg -> ok: preset part_2kg on panda_hand_tcp: 2.0000 kg, com [0.0000, "
          "0.0000, 0.0250] m" in text, "%s supervisor: set_payload acked with the values applied" % kind)
    check("payload ok: clear_payload  -> ok: no payload" in text, "%s supervisor: clear_payload acked" % kind)
    acks = [a for a in sub.acks if a.client == "cell-" + kind]
    grasp = [a for a in acks if a.command == "set_payload" and a.success]
    check(len(acks) == 2 and grasp and list(grasp[0].values)[:4] == [2.0, 0.0, 0.0, 0.025],
          "%s: two acks, set_payload's values [2, 0, 0, 0.025, ...] (%s)" %
          (kind, [(a.command, a.success, list(a.values)) for a in acks]))
    held = [s for s in sub.status if s.payload_mass > 0]
    check(held and held[-1].payload_name == "part_2kg" and held[-1].payload_source == "preset" and
          held[-1].payload_link == "panda_hand_tcp", "%s: status_t carries the payload and its source" % kind)
    live = [s for s in sub.status if s.state != status_t.STATE_STOPPED]
    check(live and live[-1].payload_mass == 0 and live[-1].payload_source == "none" and
          live[-1].payload_changes == 2, "%s: after the release status_t says none (2 changes)" % kind)
    check("payload none, changes 2" in mon.stdout, "%s: the monitor shows the payload (%s)" %
          (kind, [l for l in mon.stdout.splitlines() if l.startswith("payload")]))
    # The tool's residual while the part is held: the ticks of the held span's
    # part (log 0.3 s to 1.95 s after the grasp; the push comes at 2.0 s).
    if grasp:
        t0, t1 = held_from, held_to
        f = [(r[4][2][0] ** 2 + r[4][2][1] ** 2 + r[4][2][2] ** 2) ** 0.5 for r in sub.res
             if t0 <= r[0] <= t1 and r[2] == status_t.STATE_RUNNING and r[5][2]]
        f.sort()
        med = f[len(f) // 2] if f else float("nan")
        # The span lasts at least its 1.65 s of log on the wall however slowly
        # the bed plays it, and its residuals are all in it; 10 of them tell
        # a part the model has from the part's 19.6 N. How well it has it is
        # judged at the sender's timing (rig_accuracy, see the top).
        check(len(f) >= 10 and med < 0.5 * 19.6,
              "%s: live tool residual while the part is held: median %.3f N, max %.3f N over %d messages "
              "(the part alone is 19.6 N; the bed's loop, not the daemon, sets how far below)" %
              (kind, med, f[-1] if f else float("nan"), len(f)))


def rig_accuracy(d, cfg, sc, part):
    """The tool's residual while the part is held, the log at the sender's
    timing with the cell's commands at the same log times (see the top)."""
    log = os.path.join(sc, "can.log")
    with open(log) as f:
        t_first = float(f.readline().split()[0][1:-1])
    cmds = os.path.join(d, "cell-commands.yaml")
    with open(cmds, "w") as f:
        f.write("commands:\n  - {t: %.6f, command: set_payload, target: part_2kg}\n"
                "  - {t: %.6f, command: clear_payload}\n" % (part["attach"], part["release"]))

    def held_residuals(tag, commands):
        """The tool's residual at the held span's ticks, and the acks."""
        out = os.path.join(d, "rig-%s.jsonl" % tag)
        r = subprocess.run([BIN + "/contactd", "--config", cfg, "--replay", log, "--output", out,
                            "--streams", "none,residuals/8,events", "--quiet"] + commands,
                           capture_output=True, text=True)
        check(r.returncode == 0, "contactd --replay of the log, %s (%s)" % (tag, r.stderr.strip()[-300:]))
        if r.returncode != 0:
            return [], []
        recs = [json.loads(line) for line in open(out)]
        ee = recs[0]["sensors"].index("ee_ft")   # the header names them
        lo, hi = t_first + part["attach"] + 0.3, t_first + part["attach"] + 1.95
        f = sorted(sum(x ** 2 for x in rec["sensors"][ee]["r"][:3]) ** 0.5 for rec in recs
                   if rec["type"] == "residual" and lo <= rec["t"] <= hi and rec["state"] == "RUNNING")
        return f, [(a["command"], a["success"], a["reason"]) for a in recs if a["type"] == "ack"]

    f, _ = held_residuals("no-commands", [])
    med = f[len(f) // 2] if f else float("nan")
    check(len(f) > 1000 and med > 10.0, "negative control: without set_payload the held part reads %.2f N "
          "(%d ticks)" % (med, len(f)))
    f, acks = held_residuals("cell", ["--commands", cmds])
    check([a[:2] for a in acks] == [("set_payload", True), ("clear_payload", True)],
          "the replay took set_payload and clear_payload (%s)" % [a[2] for a in acks])
    med = f[len(f) // 2] if f else float("nan")
    check(len(f) > 1000 and med < 0.5 and f[-1] < 5.0,
          "tool residual at the sender's timing while the part is held: median %.3f N, max %.3f N over %d "
          "ticks (the part alone is 19.6 N)" % (med, f[-1] if f else float("nan"), len(f)))


def main():
    with tempfile.TemporaryDirectory(prefix="cdd-hil-") as d:
        cfg, key = configure(d)
        sc = dh.scenario("grasp", d)
        rig_accuracy(d, cfg, sc, json.load(open(os.path.join(sc, "meta.json")))["grasps"][0])
        for kind in ("C", "Python"):
            run(d, cfg, key, sc, kind)
    if dh.FAILS:
        print("%d check(s) failed" % len(dh.FAILS))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
