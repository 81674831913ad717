#!/usr/bin/env python3
"""HIL checks of the daemon's defences on a live daemon in the CAN bed (tests/hil/test_daemon_*.sh):

  daemon_security.py datagrams   crafted datagrams (a command_t string length of
                                 0xFFFFFFFF, nparams 2^31-1; the same in status_t and
                                 contacts_t) against the daemon with commands off and
                                 on, the monitor and both example supervisors: all
                                 keep running; with commands off the daemon has no
                                 receive socket at all
  daemon_security.py commands    signed commands from the C and Python clients are
                                 acked; unsigned, wrongly signed, replayed ones and a
                                 reset flood refused and counted in status_t; a signed
                                 command from a non-loopback source never reaches the
                                 daemon (its socket filter); the monitor shows it all
  daemon_security.py exposure    a group routed elsewhere than loopback refuses the
                                 start (with the fix in the message) unless lcm.network
  daemon_security.py signals     SIGHUP with a broken configuration keeps it running;
                                 with a valid one it stops with status 75 and a final
                                 status saying why; SIGTERM: 0
"""
import json, os, signal, socket, struct, subprocess, sys, tempfile, threading, time

sys.path.insert(0, "build/gen/python")
sys.path.insert(0, "tests/hil")
import lcm  # noqa: E402
from contactd import ack_t, command_t, contacts_t, status_t  # noqa: E402
import daemon_hil as dh  # noqa: E402

URL = dh.URL
BIN = "build/bin"
FAILS = []
PORT = 7667
KEY = "5e" * 32


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        FAILS.append(what)


def decoded(cls, data):
    """A message, or None: the test's own subscriber must survive what it checks."""
    try:
        m = cls.decode(data)
        return m if m.encode() == bytes(data) else None
    except Exception:
        return None


class Sub:
    def __init__(self):
        self.lc = lcm.LCM(URL)
        self.status, self.acks, self.contacts = [], [], []
        self.lc.subscribe("CONTACTD_STATUS", lambda c, d: self._add(self.status, status_t, d))
        self.lc.subscribe("CONTACTD_ACK", lambda c, d: self._add(self.acks, ack_t, d))
        self.lc.subscribe("CONTACTD_CONTACTS", lambda c, d: self._add(self.contacts, contacts_t, d))
        self.stop = False
        self.th = threading.Thread(target=self.run, daemon=True)
        self.th.start()

    def _add(self, lst, cls, data):
        m = decoded(cls, data)
        if m is not None and m.utime > 1000000000000000:   # the daemon's, not a crafted one
            lst.append(m)

    def run(self):
        while not self.stop:
            self.lc.handle_timeout(50)

    def close(self):
        self.stop = True
        self.th.join()

    def latest(self):
        live = [s for s in self.status if s.state != status_t.STATE_STOPPED]
        return live[-1] if live else None


def config(d, edits=(), name="rig.yaml"):
    """The bed's configuration with each (from, to) edit applied."""
    path = dh.bed_config(d) if not os.path.exists(os.path.join(d, "rig.yaml")) else os.path.join(d, "rig.yaml")
    text = open(path).read()
    for a, b in edits:
        assert a in text, a
        text = text.replace(a, b)
    out = os.path.join(d, name)
    with open(out, "w") as f:
        f.write(text)
    return out


def with_commands(d):
    key = os.path.join(d, "cmd.key")
    with open(key, "w") as f:
        f.write(KEY + "\n")
    os.chmod(key, 0o600)
    return config(d, [("  enabled: false\n", "  enabled: true\n  key_file: cmd.key\n")], "cmd.yaml"), key


def start(d, cfg):
    err = open(os.path.join(d, "contactd.err"), "a")
    return subprocess.Popen([BIN + "/contactd", "--config", cfg], stderr=err)


def wait_status(sub, n=2, timeout=15):
    t = time.monotonic() + timeout
    while time.monotonic() < t and len(sub.status) < n:
        time.sleep(0.05)
    return len(sub.status) >= n


def stop(p, d):
    rc, err = dh.stop_daemon(p, d)
    return rc


def lcm_sockets(pid):
    """UDP sockets of pid bound to the LCM port (from /proc)."""
    inodes = set()
    for fd in os.listdir("/proc/%d/fd" % pid):
        try:
            t = os.readlink("/proc/%d/fd/%s" % (pid, fd))
        except OSError:
            continue
        if t.startswith("socket:["):
            inodes.add(t[8:-1])
    n = 0
    for line in open("/proc/net/udp").read().splitlines()[1:]:
        f = line.split()
        if int(f[1].split(":")[1], 16) == PORT and f[9] in inodes:
            n += 1
    return n


class Remote:
    """Another host: a network namespace at the end of a veth pair."""

    def __enter__(self):
        mod = "/usr/lib/uml/modules/%s/kernel/drivers/net/veth.ko" % os.uname().release
        if os.path.exists(mod):
            subprocess.run(["insmod", mod], stderr=subprocess.DEVNULL)
        self.ns = subprocess.Popen(["unshare", "-n", "sleep", "600"])
        time.sleep(0.3)
        sh = lambda *a: subprocess.run(list(a), check=True)
        sh("ip", "link", "add", "cdv0", "type", "veth", "peer", "name", "cdv1")
        sh("ip", "link", "set", "cdv1", "netns", str(self.ns.pid))
        sh("ip", "addr", "add", "10.9.0.1/24", "dev", "cdv0")
        sh("ip", "link", "set", "cdv0", "up")
        self.nsx(["ip", "addr", "add", "10.9.0.2/24", "dev", "cdv1"])
        self.nsx(["ip", "link", "set", "cdv1", "up"])
        self.nsx(["ip", "link", "set", "lo", "up"])
        time.sleep(0.3)
        return self

    def nsx(self, cmd):
        subprocess.run(["nsenter", "-t", str(self.ns.pid), "-n"] + cmd, check=True)

    def send(self, data, host, port):
        self.nsx([dh.sys.executable, "-c", "import socket,sys; s=socket.socket(socket.AF_INET,socket.SOCK_DGRAM); "
                  "s.sendto(bytes.fromhex(sys.argv[1]), (sys.argv[2], int(sys.argv[3])))", data.hex(), host, str(port)])

    def __exit__(self, *a):
        subprocess.run(["ip", "link", "del", "cdv0"], stderr=subprocess.DEVNULL)
        self.ns.kill()
        self.ns.wait()


def crafted():
    """The datagrams of the report, built byte by byte after each type's fingerprint."""
    fp = {c: c().encode()[:8] if c is not command_t else None for c in (status_t, contacts_t)}
    cm = command_t()
    cm.client, cm.command, cm.target, cm.mac = "", "", "", b""
    fp[command_t] = cm.encode()[:8]
    return {
        "CONTACTD_COMMAND": [fp[command_t] + struct.pack(">qqI", 1, 2, 0xFFFFFFFF) + b"x\0",
                             fp[command_t] + struct.pack(">qqi", 1, 2, 2) + b"a\0" + struct.pack(">i", 5) + b"tare\0"
                             + struct.pack(">i", 1) + b"\0" + struct.pack(">i", 0x7FFFFFFF)],
        "CONTACTD_STATUS": [fp[status_t] + struct.pack(">qqbI", 1, 2, 1, 0xFFFFFFFF)],
        "CONTACTD_CONTACTS": [fp[contacts_t] + struct.pack(">qqqbqiI", 1, 2, 3, 1, 0, 1, 0xFFFFFFFF) + b"x\0",
                              fp[contacts_t] + struct.pack(">qqqbqii", 1, 2, 3, 1, 0, 0, 0x7FFFFFFF)],
    }


def send_crafted(times=20):
    lc = lcm.LCM(URL)
    for _ in range(times):
        for ch, ds in crafted().items():
            for data in ds:
                lc.publish(ch, data)
        time.sleep(0.01)


def mode_datagrams(d):
    sub = Sub()
    cfg = config(d)
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon (commands off)")
    check(lcm_sockets(p.pid) == 0, "commands off: the daemon has no socket on the LCM port (%d)" % lcm_sockets(p.pid))
    mon = subprocess.Popen([BIN + "/contactd-monitor", "--url", URL, "--json", "--interval", "0.2"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    sup = [subprocess.Popen([BIN + "/contactd-supervisor-example", "--url", URL, "--json"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True),
           subprocess.Popen([dh.sys.executable, "tools/examples/supervisor.py", "--url", URL, "--json"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)]
    # Each says when it listens ("listening" / "ready" on stderr).
    for q in [mon] + sup:
        q.stderr.readline()
    time.sleep(0.5)
    before = len(sub.status)
    send_crafted()
    time.sleep(1.5)
    check(p.poll() is None, "the daemon survived the crafted datagrams")
    check(len(sub.status) > before, "and still publishes (%d status messages after)" % (len(sub.status) - before))
    for name, q in (("contactd-monitor", mon), ("C supervisor", sup[0]), ("Python supervisor", sup[1])):
        check(q.poll() is None, "%s survived the crafted datagrams" % name)
        q.terminate()
        _, err = q.communicate(timeout=10)
        check("did not decode" in err or "refused" in err or "not a contacts_t" in err,
              "%s said it refused them (%r)" % (name, err.strip()[-120:]))
    check(stop(p, d) == 0, "the daemon exits 0 on SIGTERM")
    # Commands on: the channel is subscribed, the crafted commands counted, not decoded.
    cfg, key = with_commands(d)
    sub.status.clear()
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon (commands on)")
    check(lcm_sockets(p.pid) == 1, "commands on: one receive socket (%d)" % lcm_sockets(p.pid))
    send_crafted()
    time.sleep(1.0)
    check(p.poll() is None, "the daemon with commands on survived the crafted commands")
    s = sub.latest()
    check(s is not None and s.commands_malformed == 40,
          "40 malformed commands counted in status_t (%s)" % (s.commands_malformed if s else None))
    check(s is not None and s.commands_received == 0, "none of them taken for a command")
    check(stop(p, d) == 0, "exits 0")
    sub.close()


def client(kind, key, *args, client_name="cell"):
    cmd = ([BIN + "/contactd-command"] if kind == "C" else [dh.sys.executable, "tools/examples/command.py"])
    r = subprocess.run(cmd + ["--key", key, "--url", URL, "--client", client_name, "--timeout", "5"] + list(args),
                       capture_output=True, text=True)
    return r.returncode, (r.stdout + r.stderr).strip()


def mode_commands(d):
    sub = Sub()
    cfg, key = with_commands(d)
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon")
    # Signed by either client: answered (the bed has no robot data: refused by
    # the loop for a reason of its own, which is still an answer to a genuine command).
    for kind in ("C", "Python"):
        rc, out = client(kind, key, "set_thresholds", "ee_ft", "20", "12", "5", "3", client_name="cell-" + kind)
        lines = out.split("\n")
        check(rc == 0 and lines[0].startswith("ok") and lines[1:] == ["values 20 12 5 3"],
              "%s client: signed set_thresholds acked ok with the values applied (%d %r)" % (kind, rc, out))
    s = None
    time.sleep(0.5)
    s = sub.latest()
    check(s is not None and s.force_on[list(s.segment_names).index("ee_ft")] == 20.0,
          "status_t carries the thresholds in force")
    check(s is not None and s.last_accepted.startswith("cell-Python "), "status_t: last accepted (%r)" %
          (s.last_accepted if s else None))
    # Another key: refused as unauthenticated.
    bad = os.path.join(d, "bad.key")
    with open(bad, "w") as f:
        f.write("00" * 32)
    os.chmod(bad, 0o600)
    rc, out = client("Python", bad, "set_thresholds", "ee_ft", "1e300", "1", "1", "0.5", client_name="attacker")
    check(rc == 1 and "not authenticated" in out, "a wrongly signed command refused (%r)" % out)
    # A key file others can read: the client refuses to use it.
    os.chmod(bad, 0o644)
    rc, out = client("C", bad, "tare")
    check(rc == 3 and "readable by its owner only" in out, "C client refuses a world-readable key (%r)" % out)
    # The same seq twice.
    rc1, _ = client("C", key, "--seq", "5", "tare", "nosuch", client_name="replayer")
    rc2, out = client("C", key, "--seq", "5", "tare", "nosuch", client_name="replayer")
    check(rc1 == 1 and rc2 == 1 and "seq not above" in out, "a replayed seq refused (%r)" % out)
    # A reset flood at 200 Hz: all but the first refused.
    import command as cl   # tools/examples/command.py
    lc = lcm.LCM(URL)
    t0 = time.time_ns() // 1000
    for k in range(20):
        m = command_t()
        m.utime = time.time_ns() // 1000
        m.seq, m.client, m.command, m.target, m.params, m.nparams = t0 + k, "flood", "reset_observer", "", [], 0
        lc.publish("CONTACTD_COMMAND", cl.sign(m, bytes.fromhex(KEY)).encode())
        time.sleep(0.005)
    time.sleep(1.5)
    acks = [a for a in sub.acks if a.client == "flood"]
    ok = [a for a in acks if a.success]
    check(len(acks) == 20 and len(ok) <= 1 and all("at most every" in a.reason or "rate limit" in a.reason
                                                   for a in acks if not a.success),
          "a reset flood at 200 Hz: %d answered, %d accepted, the rest refused (%s)" %
          (len(acks), len(ok), sorted(set(a.reason for a in acks))))
    # A signed command from another host never arrives: no ack, not counted.
    # The other host is a network namespace behind a veth pair (10.9.0.2 ->
    # 10.9.0.1); it sends to the daemon's port directly, as LCM's INADDR_ANY
    # receive socket would take it.
    def packet(name):
        m = command_t()
        m.utime = time.time_ns() // 1000
        m.seq, m.client, m.command, m.target, m.params, m.nparams = m.utime, name, "tare", "", [], 0
        cl.sign(m, bytes.fromhex(KEY))
        # LCM's datagram header (short message): magic, sequence, channel, NUL, payload.
        return struct.pack(">II", 0x4c433032, 1) + b"CONTACTD_COMMAND\0" + m.encode()

    with Remote() as r:
        r.send(packet("remote-host"), "10.9.0.1", PORT)
        time.sleep(1.5)
    check(not [a for a in sub.acks if a.client == "remote-host"],
          "a signed command from another host did not reach the daemon (no ack)")
    # The same from this host does (the filter is what stopped it).
    s4 = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s4.sendto(packet("this-host"), ("127.0.0.1", PORT))
    s4.close()
    time.sleep(1.5)
    check([a for a in sub.acks if a.client == "this-host"], "the same datagram from this host did (answered)")
    # The monitor shows the command activity.
    r = subprocess.run([BIN + "/contactd-monitor", "--url", URL, "--once", "--json", "--timeout", "10"],
                       capture_output=True, text=True)
    try:
        st = json.loads(r.stdout.splitlines()[-1])["status"]
    except (ValueError, IndexError, KeyError):
        st = None
    check(st is not None and st["commands_unauthenticated"] >= 1 and st["commands_replayed"] >= 1 and
          st["last_refused"], "the monitor shows the refusals (%s)" % ({k: st[k] for k in (
              "commands_received", "commands_rejected", "commands_unauthenticated", "commands_replayed",
              "last_accepted", "last_refused")} if st else r.stderr.strip()[-200:]))
    r = subprocess.run([BIN + "/contactd-monitor", "--url", URL, "--once", "--timeout", "10"],
                       capture_output=True, text=True)
    check("last refused:" in r.stdout and "commands on" in r.stdout, "and its text view too")
    check(stop(p, d) == 0, "exits 0")
    # Negative control: opened deliberately (lcm.network: true, no filter),
    # the same command from the other host does arrive.
    net = config(d, [("  network: false\n", "  network: true\n")], "cmdnet.yaml")
    with open(net, "w") as f:
        f.write(open(cfg).read().replace("  network: false\n", "  network: true\n"))
    sub.status.clear()
    p = start(d, net)
    check(wait_status(sub), "status from the daemon with lcm.network: true")
    with Remote() as r:
        r.send(packet("remote-open"), "10.9.0.1", PORT)
        time.sleep(1.5)
    check([a for a in sub.acks if a.client == "remote-open"],
          "negative control: with lcm.network: true the other host's command arrives")
    check(stop(p, d) == 0, "exits 0")
    sub.close()


def mode_exposure(d):
    cfg = config(d)
    # The group routed through a CAN interface stands for a LAN one here (the
    # bed has no other): the kernel would join it there.
    subprocess.run(["ip", "route", "add", "239.255.76.67/32", "dev", "vcan0"], check=True)
    try:
        r = subprocess.run([BIN + "/contactd", "--config", cfg], capture_output=True, text=True, timeout=20)
        check(r.returncode == 1 and "is routed through vcan0, not loopback" in r.stderr and
              "ip route add 239.255.76.67/32 dev lo" in r.stderr and "lcm.network: true" in r.stderr,
              "a group routed away from loopback refuses the start (%d, %r)" % (r.returncode, r.stderr.strip()[-300:]))
        net = config(d, [("  network: false\n", "  network: true\n")], "net.yaml")
        p = subprocess.Popen([BIN + "/contactd", "--config", net], stderr=subprocess.PIPE, text=True)
        time.sleep(3)
        check(p.poll() is None, "with lcm.network: true it starts")
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=15)
        check(p.returncode == 0 and "lcm.network: true" in err, "and warns that the group is reachable (%r)" %
              err.strip()[-200:])
    finally:
        subprocess.run(["ip", "route", "del", "239.255.76.67/32", "dev", "vcan0"])


def mode_signals(d):
    sub = Sub()
    cfg = config(d)
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon")
    good = open(cfg).read()
    with open(cfg, "w") as f:
        f.write(good.replace("priority: 0 ", "priority: 500 "))
    p.send_signal(signal.SIGHUP)
    time.sleep(2)
    check(p.poll() is None, "SIGHUP with a broken configuration: still running")
    with open(cfg, "w") as f:
        f.write(good)
    p.send_signal(signal.SIGHUP)
    try:
        rc = p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        rc = "hung"
    time.sleep(0.5)
    err = open(os.path.join(d, "contactd.err")).read()
    check(rc == 75, "SIGHUP with a valid configuration: exit status 75, which Restart=on-failure restarts (got %s)" % rc)
    check("the configuration is not valid, keeping the running one" in err and "rt.priority" in err,
          "the broken one was named and refused")
    fin = [s for s in sub.status if s.state == status_t.STATE_STOPPED]
    check(fin and fin[-1].cause == "restart requested (SIGHUP)", "final status: restart requested (SIGHUP)")
    sub.close()


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else ""
    fn = {"datagrams": mode_datagrams, "commands": mode_commands, "exposure": mode_exposure,
          "signals": mode_signals}.get(mode)
    if not fn:
        sys.exit(__doc__)
    sys.path.insert(0, "tools/examples")
    with tempfile.TemporaryDirectory(prefix="cdd-sec-") as d:
        fn(d)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
