#!/usr/bin/env python3
"""HIL check of payloads at run time on a live daemon in the CAN bed (tests/hil/test_daemon_payload.sh):
the grasp scenario (tests/scenarios/grasp.yaml: a 2 kg part taken at 1.0 s of
log time, let go at 4.6 s) put on the buses by the replayer while an example
supervisor, C and then Python, acts as the cell controller: the gripper
events "grasp part_2kg" and "release" reach its stdin at those log times and
it sends the signed set_payload / clear_payload. Checked: both acks with the
values applied, status_t's payload and source while the part is held and
none after, the monitor showing it, and the tool's residual while the part
is held (between the grasp's settling and the push on the hand) down in its
noise instead of the part's 20 N.

The bed runs the loop far below 8 kHz with millisecond wake-up jitter and
cannot keep a log's pace, so the log is played in three parts with the
events between them; the part's weight appears when the second part starts,
a moment after the model has it (docs/supervisor.md: live, model and part
agree to within the command's latency). The residual is checked from 0.3 s
into the second part, not at the grasp.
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
                                  "cell-" + kind, "--heartbeat-ms", "600000"], stdin=subprocess.PIPE, stdout=out,
                           stderr=subprocess.STDOUT, text=True)
    time.sleep(1.0)
    # The bed cannot keep a log's pace (its loop runs far below 8 kHz and the
    # replayer with it), so wall time says nothing of log time: the log is
    # played in three parts, and the cell program's gripper events are sent
    # between them, when the part is taken (log 1.0 s) and let go (4.6 s).
    meta = json.load(open(os.path.join(sc, "meta.json")))
    part = meta["grasps"][0]
    parts = split(os.path.join(sc, "can.log"), d, [part["attach"], part["release"]])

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
    held_from = time.time_ns() // 1000
    dh.replay(parts[1], d, "replay-%s-1" % kind)
    event("release", "clear_payload")
    dh.replay(parts[2], d, "replay-%s-2" % kind)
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
    # The tool's residual while the part is held, from 0.3 s to 1.95 s of wall
    # time into the second part of the log (the replayer never runs ahead of
    # the log, and the push on the hand comes 2 s of log time after the grasp).
    if grasp:
        t0 = held_from + 300000
        t1 = held_from + 1950000   # the push starts 2.0 s of log after the grasp
        f = [(r[4][2][0] ** 2 + r[4][2][1] ** 2 + r[4][2][2] ** 2) ** 0.5 for r in sub.res
             if t0 <= r[0] <= t1 and r[2] == status_t.STATE_RUNNING and r[5][2]]
        f.sort()
        med = f[len(f) // 2] if f else float("nan")
        # The bed delivers 19 to 400 residual messages in that window (of
        # 13 000 published), depending on the host's load and its stalls;
        # 10 spread over it tell 0.1 N from the part's 19.6 N.
        check(len(f) >= 10 and med < 0.5 and f[-1] < 5.0,
              "%s: tool residual while the part is held: median %.3f N, max %.3f N over %d messages "
              "(the part alone is 19.6 N)" % (kind, med, f[-1] if f else float("nan"), len(f)))


def main():
    with tempfile.TemporaryDirectory(prefix="cdd-hil-") as d:
        cfg, key = configure(d)
        sc = dh.scenario("grasp", d)
        for kind in ("C", "Python"):
            run(d, cfg, key, sc, kind)
    if dh.FAILS:
        print("%d check(s) failed" % len(dh.FAILS))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
