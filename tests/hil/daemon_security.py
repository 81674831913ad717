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
  daemon_security.py wire        the two datagrams that crash liblcm subscribers (a
                                 fragment at offset 0xFFFFFF00; a channel without its
                                 NUL) on every channel, from this host and from
                                 another, against the daemon with commands on, the
                                 monitor, both supervisors, both command clients,
                                 contactd-view's server and contactd-logger: all
                                 keep running and working, from another host nothing
                                 arrives; a plain liblcm subscriber dies of them
  daemon_security.py wire-open   the same from another host with the group opened
                                 (--network, lcm.network: true): it arrives, is
                                 refused, and nothing dies of it
  daemon_security.py spoof       supervisors believe only contactd: with the daemon in
                                 FAULT, spoofed "RUNNING, no contact" contacts_t from
                                 this host and another never make either supervisor
                                 decide NONE; after the daemon is killed, neither do
                                 200 Hz spoofs nor replays of its own messages; a
                                 forged success ack never beats the daemon's real
                                 refusal of a set_payload (10 runs per supervisor)
  daemon_security.py busoff      a forged bus-off error frame on a bus whose data keeps
                                 coming is not believed (the bus stays error-active,
                                 counted as refuted); the same report with the bus
                                 silent after it is (negative control)
  daemon_security.py exposure    a group routed elsewhere than loopback refuses the
                                 start (with the fix in the message) unless lcm.network
  daemon_security.py signals     SIGHUP with a broken configuration keeps it running;
                                 with a valid one it stops with status 75 and a final
                                 status saying why; SIGTERM: 0
"""
import json, os, signal, socket, struct, subprocess, sys, tempfile, threading, time

sys.path.insert(0, "build/gen/python")
sys.path.insert(0, "tests/hil")
sys.path.insert(0, "wire")
import lcmwire  # noqa: E402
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
    """The test's own subscriber: it must survive what it checks (wire/lcmwire.py)."""

    def __init__(self):
        self.lc = lcmwire.Receiver(URL)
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
        """One datagram, or a list of them in order (one process for all)."""
        many = data if isinstance(data, list) else [data]
        self.nsx([dh.sys.executable, "-c", "import socket,sys,time; s=socket.socket(socket.AF_INET,socket.SOCK_DGRAM)\n"
                  "for h in sys.argv[3].split(','): s.sendto(bytes.fromhex(h), (sys.argv[1], int(sys.argv[2]))); "
                  "time.sleep(0.002)", host, str(port), ",".join(d.hex() for d in many)])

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
    lc = lcmwire.Sender(URL)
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
    pub = ["--pubkey", dh.bed_public_key(d)]   # the bed's daemon signs its outputs
    sup = [subprocess.Popen([BIN + "/contactd-supervisor-example", "--url", URL, "--json"] + pub,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True),
           subprocess.Popen([dh.sys.executable, "tools/examples/supervisor.py", "--url", URL, "--json"] + pub,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)]
    # Each says when it listens ("listening" / "ready" on stderr).
    for q in [mon] + sup:
        for _ in range(5):
            line = q.stderr.readline()
            if not line or "listening" in line or line.startswith("ready"):
                break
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


PUBKEY = []   # the bed's public key, once its configuration is written


def client(kind, key, *args, client_name="cell"):
    cmd = ([BIN + "/contactd-command"] if kind == "C" else [dh.sys.executable, "tools/examples/command.py"])
    pk = ["--pubkey", PUBKEY[0]] if PUBKEY and os.path.exists(PUBKEY[0]) else []
    r = subprocess.run(cmd + ["--key", key, "--url", URL, "--client", client_name, "--timeout", "5"] + pk + list(args),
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
    # Recorded and replayed: the same bytes 200 times get one answer; an older
    # command of the same client after a newer one is refused.
    import command as cl0   # tools/examples/command.py
    rec = command_t()
    rec.utime = time.time_ns() // 1000
    rec.seq, rec.client, rec.command, rec.target, rec.params, rec.nparams = 5, "replayer", "tare", "nosuch", [], 0
    data = cl0.sign(rec, bytes.fromhex(KEY)).encode()
    tx0 = lcmwire.Sender(URL)
    for _ in range(200):
        tx0.publish("CONTACTD_COMMAND", data)
    time.sleep(1.5)
    answers = [a for a in sub.acks if a.client == "replayer" and a.seq == 5]
    check(len(answers) == 1, "200 copies of one command: %d answer(s)" % len(answers))
    rc1, _ = client("C", key, "--seq", "7", "tare", "nosuch", client_name="replayer2")
    old = command_t()
    old.utime = time.time_ns() // 1000 - 300000
    old.seq, old.client, old.command, old.target, old.params, old.nparams = 6, "replayer2", "tare", "nosuch", [], 0
    tx0.publish("CONTACTD_COMMAND", cl0.sign(old, bytes.fromhex(KEY)).encode())
    time.sleep(1.0)
    late = [a for a in sub.acks if a.client == "replayer2" and a.seq == 6]
    check(rc1 == 1 and late and "not after the client's last command" in late[0].reason,
          "a command older than the client's last refused (%r)" % (late[0].reason if late else None))
    # A reset flood at 200 Hz: all but the first refused.
    import command as cl   # tools/examples/command.py
    lc = lcmwire.Sender(URL)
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

CHANNELS = ["CONTACTD_COMMAND", "CONTACTD_STATUS", "CONTACTD_CONTACTS", "CONTACTD_RESIDUAL", "CONTACTD_ACK",
            "CONTACTD_EVENTS"]


def attacks(seq):
    """The two datagrams of the report on every channel: the 23-byte kind (a
    header and the channel without its NUL, no payload: liblcm hands on
    data_size 4294967295) first, then the fragment pair (1000 bytes
    announced, then a fragment at offset 0xFFFFFF00: liblcm's 32-bit bounds
    check wraps and memcpy writes 4 GiB away)."""
    out = [struct.pack(">II", lcmwire.MAGIC_SHORT, seq) + ch.encode() for ch in CHANNELS]
    for k, ch in enumerate(CHANNELS):
        out.append(struct.pack(">IIIIHH", lcmwire.MAGIC_FRAG, seq + k, 1000, 0, 0, 2) + ch.encode() + b"\0" + bytes(100))
        out.append(struct.pack(">IIIIHH", lcmwire.MAGIC_FRAG, seq + k, 1000, 0xFFFFFF00, 1, 2) + bytes(300))
    return out


def send_local(data, times=5):
    """To the group and straight to the port on 127.0.0.1, from one socket."""
    s4 = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for _ in range(times):
        for d in data:
            s4.sendto(d, ("239.255.76.67", PORT))
            time.sleep(0.002)
            s4.sendto(d, ("127.0.0.1", PORT))
            time.sleep(0.002)
    s4.close()


class Programs:
    """Every contactd program that listens, started on the bed's group."""

    def __init__(self, d, tag, net=False, view=True):
        self.d, self.tag, self.procs, self.logs = d, tag, {}, {}
        extra = ["--network"] if net else []
        py = dh.sys.executable
        self.start("contactd-monitor", [BIN + "/contactd-monitor", "--url", URL, "--json", "--interval", "0.2"] + extra)
        pub = ["--pubkey", dh.bed_public_key(d)]   # the bed's daemon signs its outputs
        self.start("C supervisor", [BIN + "/contactd-supervisor-example", "--url", URL, "--json", "--every"] + pub + extra)
        self.start("Python supervisor", [py, "tools/examples/supervisor.py", "--url", URL, "--json", "--every"] + pub + extra)
        self.rec = os.path.join(d, "rec-%s.lcm" % tag)
        self.start("contactd-logger", [BIN + "/contactd-logger", "--url", URL, "--force", self.rec] + extra)
        if view:
            self.start("contactd-view", [BIN + "/contactd-view", "--live", "--url", URL, "--port", "0"])

    def start(self, name, cmd):
        out = open(os.path.join(self.d, "%s-%s.out" % (name.replace(" ", "_"), self.tag)), "w+")
        err = open(os.path.join(self.d, "%s-%s.err" % (name.replace(" ", "_"), self.tag)), "w+")
        self.procs[name] = subprocess.Popen(cmd, stdout=out, stderr=err)
        self.logs[name] = (out, err)

    def text(self, name, which=1):
        f = self.logs[name][which]
        f.flush()
        with open(f.name) as g:
            return g.read()

    def view_base(self):
        for _ in range(1200):   # a minute: the bed is slow to start Python
            m = __import__("re").search(r"open (http://\S+)", self.text("contactd-view", 0))
            if m:
                return m.group(1)
            time.sleep(0.05)
        return None

    def alive(self):
        return {n: p.poll() for n, p in self.procs.items()}

    def stop(self):
        for name, p in self.procs.items():
            p.send_signal(signal.SIGINT if name == "contactd-logger" else signal.SIGTERM)
        rcs = {}
        for name, p in self.procs.items():
            try:
                rcs[name] = p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                rcs[name] = "hung"
        return rcs


def refusals(progs):
    """What each program said it refused (stderr), by program."""
    keys = ("not valid LCM", "did not decode", "refused")
    return {n: any(k in progs.text(n) for k in keys) for n in ("contactd-monitor", "C supervisor",
                                                              "Python supervisor")}


def monitor_status_count(progs):
    for line in reversed(progs.text("contactd-monitor", 0).splitlines()):
        try:
            return json.loads(line)["received"]["status"]
        except (ValueError, KeyError):
            continue
    return -1


def mode_wire(d):
    sub = Sub()
    cfg, key = with_commands(d)
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon (commands on)")
    progs = Programs(d, "local")
    base = progs.view_base()
    check(base is not None, "contactd-view --live serves (%s)" % base)
    time.sleep(2.0)
    # Both command clients wait for an ack that does not come (their command
    # goes to a channel nobody reads) while the datagrams arrive.
    nobody = os.path.join(d, "nobody.yaml")
    with open(nobody, "w") as f:
        f.write(open(cfg).read().replace("command: CONTACTD_COMMAND", "command: CONTACTD_NOBODY"))
    waiting = [subprocess.Popen(c + ["--key", key, "--config", nobody, "--url", URL, "--timeout", "6", "tare"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
               for c in ([BIN + "/contactd-command"], [dh.sys.executable, "tools/examples/command.py"])]
    time.sleep(0.5)
    before = len(sub.status)
    s0 = sub.latest()
    # From another host first: nothing of it may reach any program.
    with Remote() as r:
        r.send(attacks(100) * 3, "10.9.0.1", PORT)
        time.sleep(1.0)
    check(all(v is None for v in progs.alive().values()) and p.poll() is None,
          "datagrams from another host: every program still runs (%s)" % progs.alive())
    check(not any(refusals(progs).values()), "and none of them received any (the loopback filter): %s" %
          refusals(progs))
    s1 = sub.latest()
    check(s0 is not None and s1 is not None and s1.commands_malformed == s0.commands_malformed,
          "the daemon received none either (commands_malformed %s -> %s)" %
          (s0.commands_malformed if s0 else None, s1.commands_malformed if s1 else None))
    # A plain liblcm subscriber beside them (it waits 10 s at most): the negative control.
    ctl = [subprocess.Popen([BIN + "/hil/bed_lcm", "sub", ch, "3"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True) for ch in ("CONTACTD_EVENTS", "CONTACTD_ACK")]
    for c in ctl:
        c.stderr.readline()   # "ready"
    t_attack = time.time_ns() // 1000
    m0 = monitor_status_count(progs)
    send_local(attacks(200))
    time.sleep(2.0)
    alive = progs.alive()
    check(p.poll() is None, "the daemon with commands on survived both datagrams on every channel")
    check(len(sub.status) > before, "and still publishes")
    s2 = sub.latest()
    check(s2 is not None and s2.commands_malformed > s1.commands_malformed and s2.commands_received == 0,
          "the daemon counted them as malformed (%s), none taken for a command" %
          (s2.commands_malformed if s2 else None))
    for name, rc in alive.items():
        check(rc is None, "%s survived both datagrams on every channel (%s)" % (name, rc))
    check(all(refusals(progs).values()), "monitor and both supervisors said what they refused: %s" %
          {n: progs.text(n).strip().splitlines()[-1:] for n in refusals(progs)})
    time.sleep(1.0)
    check(monitor_status_count(progs) > m0, "the monitor still takes status messages (%d -> %d)" %
          (m0, monitor_status_count(progs)))
    for name in ("C supervisor", "Python supervisor"):
        n1 = len(progs.text(name, 0).splitlines())
        time.sleep(0.5)
        check(len(progs.text(name, 0).splitlines()) > n1, "%s still decides on contacts_t" % name)
    try:
        with __import__("urllib.request").request.urlopen(base + "api/state", timeout=10) as f:
            st = json.loads(f.read())
        check(st["received"]["status"] > 0, "contactd-view's server still answers and receives (%s)" %
              st["received"])
    except Exception as e:   # noqa: BLE001 (any failure is the finding)
        check(False, "contactd-view's server still answers (%s)" % e)
    for w, name in zip(waiting, ("C", "Python")):
        out, err = w.communicate(timeout=20)
        check(w.returncode == 2 and "no ack" in err, "%s command client waited through them and ended as it "
              "should with no ack (exit %s, %r)" % (name, w.returncode, err.strip()[-120:]))
    for name, kind in (("C", "C"), ("Python", "Python")):
        rc, out = client(kind, key, "set_thresholds", "ee_ft", "20", "12", "5", "3", client_name="after-" + name)
        check(rc == 0 and out.startswith("ok"), "%s command client works after them (%d %r)" % (name, rc, out[-120:]))
    rcs = progs.stop()
    check(rcs["contactd-logger"] == 0, "contactd-logger ends 0 on SIGINT (%s)" % rcs["contactd-logger"])
    import lcm   # an independent reader of the log (liblcm's)
    late = [e for e in lcm.EventLog(progs.rec, "r") if e.timestamp > t_attack + 500000]
    check(any(e.channel == "CONTACTD_STATUS" for e in late),
          "contactd-logger recorded on after them (%d messages after the attack)" % len(late))
    check("datagrams refused" in progs.text("contactd-logger") and
          " 0 datagrams refused" not in progs.text("contactd-logger"),
          "and said how many it refused (%r)" % progs.text("contactd-logger").strip().splitlines()[-1:])
    for c, ch in zip(ctl, ("CONTACTD_EVENTS", "CONTACTD_ACK")):
        try:
            c.wait(timeout=5)
        except subprocess.TimeoutExpired:
            c.kill()
            c.wait()
        err = c.stderr.read()
        check(c.returncode == -signal.SIGSEGV, "negative control: a plain liblcm subscriber to %s dies of them "
              "(SIGSEGV; got %s)" % (ch, c.returncode))
        # (The 23-byte datagram makes liblcm read the channel past the datagram,
        # into whatever its ring buffer holds: what it then hands on varies.)
        if "data_size" in err:
            print("note: liblcm handed a subscriber of %s %s" % (ch, err.strip().splitlines()[-1]))
    check(stop(p, d) == 0, "the daemon exits 0")
    sub.close()


def mode_wire_open(d):
    """Negative control of the loopback filter: opened deliberately, the other
    host's datagrams do arrive (and are refused), and nothing dies of them."""
    sub = Sub()
    cfg, key = with_commands(d)
    net = os.path.join(d, "cmdnet2.yaml")
    with open(net, "w") as f:
        f.write(open(cfg).read().replace("  network: false\n", "  network: true\n"))
    p = start(d, net)
    check(wait_status(sub), "status from the daemon with lcm.network: true")
    progs = Programs(d, "net", net=True, view=False)
    time.sleep(3.0)
    with Remote() as r:
        r.send(attacks(300) * 3, "10.9.0.1", PORT)
        time.sleep(1.5)
    s3 = sub.latest()
    got = refusals(progs)
    got["contactd"] = bool(s3 and s3.commands_malformed > 0)
    check(p.poll() is None and all(v is None for v in progs.alive().values()),
          "opened (--network, lcm.network: true), every program survives the other host's datagrams (%s)" %
          progs.alive())
    check(any(got.values()), "negative control: opened, the other host's datagrams do arrive (refused by %s)" %
          [n for n, v in got.items() if v])
    progs.stop()
    check(stop(p, d) == 0, "exits 0")
    sub.close()


def with_signing(d, cfg, name="signed.yaml"):
    """cfg with an output key pair of its own (contactd-keygen) in lcm:
    (the bed's configuration has one already)."""
    if "sign_key:" in open(cfg).read():
        return cfg, dh.bed_public_key(d)
    key = os.path.join(d, "out.key")
    if not os.path.exists(key):
        subprocess.run([BIN + "/contactd-keygen", key], check=True, capture_output=True)
    out = os.path.join(d, name)
    with open(out, "w") as f:
        f.write(open(cfg).read().replace("  network: false\n", "  network: false\n  sign_key: %s\n  public_key: %s.pub\n"
                                         % (key, key)))
    return out, key + ".pub"


def spoof_contacts(tick, seq, instance=0):
    """What an impostor sends: "RUNNING, no contact", now."""
    m = contacts_t()
    m.utime, m.tick, m.seq, m.instance, m.state = time.time_ns() // 1000, tick, seq, instance, status_t.STATE_RUNNING
    m.suppressed, m.contacts, m.sig = [], [], b""
    return m.encode()


def decisions(path):
    out = []
    for line in open(path).read().splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            pass
    return out


def mode_spoof(d):
    sub = Sub()
    cfg, key = with_commands(d)
    cfg, pub = with_signing(d, cfg)
    raw = []   # the daemon's own contacts_t, as they came
    rx = lcmwire.Receiver(URL)
    rx.subscribe("CONTACTD_CONTACTS", lambda ch, data: raw.append(bytes(data)))
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon (signing its outputs)")
    s0 = sub.latest()
    check(s0 is not None and s0.nsig == 64, "its status is signed (nsig %s)" % (s0.nsig if s0 else None))
    sups = {}
    for name, cmd in (("C", [BIN + "/contactd-supervisor-example"]),
                      ("Python", [dh.sys.executable, "tools/examples/supervisor.py"])):
        out = os.path.join(d, "sup-%s.jsonl" % name)
        sups[name] = (subprocess.Popen(cmd + ["--url", URL, "--pubkey", pub, "--json", "--heartbeat-ms", "1000"],
                                       stdout=open(out, "w"), stderr=subprocess.PIPE, text=True), out)
    for q, _ in sups.values():
        q.stderr.readline()
    for _ in range(30):
        rx.handle_timeout(50)
    time.sleep(1.0)
    # The daemon is in FAULT (no robot on the bed's buses): the supervisors stop.
    # From another host: 20 spoofed "RUNNING" datagrams, straight to the port.
    def lcm_dgram(ch, payload, seq=1):
        return struct.pack(">II", lcmwire.MAGIC_SHORT, seq) + ch.encode() + b"\0" + payload
    with Remote() as r:
        r.send([lcm_dgram("CONTACTD_CONTACTS", spoof_contacts(10 ** 9 + k, 10 ** 9 + k), k) for k in range(20)],
               "10.9.0.1", PORT)
        time.sleep(1.0)
    # From this host: 200 Hz for a second, unsigned.
    tx = lcmwire.Sender(URL)
    for k in range(200):
        tx.publish("CONTACTD_CONTACTS", spoof_contacts(2 * 10 ** 9 + k, 2 * 10 ** 9 + k))
        time.sleep(0.005)
    time.sleep(0.5)
    for name, (q, out) in sups.items():
        rows = decisions(out)
        none = [r for r in rows if r["decision"] != "STOP"]
        spoofs = [r for r in rows if "not from contactd" in r["reason"]]
        check(rows and not none, "%s supervisor, daemon in FAULT: never anything but STOP through 20 spoofs from "
              "another host and 200 from this one (%d decisions, %d not STOP)" % (name, len(rows), len(none)))
        check(spoofs, "%s supervisor said the spoofs were not from contactd (%r)" %
              (name, spoofs[0]["reason"] if spoofs else rows[-1:]))
    # The daemon killed: spoofs at 200 Hz and replays of its own messages.
    for _ in range(10):
        rx.handle_timeout(20)
    captured = raw[-50:]
    check(len(captured) >= 10, "captured %d of the daemon's own contacts_t to replay" % len(captured))
    marks = {name: len(decisions(out)) for name, (q, out) in sups.items()}
    p.kill()
    p.wait()
    t_end = time.monotonic() + 2.0
    k = 0
    while time.monotonic() < t_end:
        tx.publish("CONTACTD_CONTACTS", spoof_contacts(3 * 10 ** 9 + k, 3 * 10 ** 9 + k))
        if captured:
            tx.publish("CONTACTD_CONTACTS", captured[k % len(captured)])
        k += 1
        time.sleep(0.005)
    time.sleep(0.3)
    for name, (q, out) in sups.items():
        rows = decisions(out)[marks[name]:]
        check(all(r["decision"] == "STOP" for r in rows) and
              any("not from contactd" in r["reason"] or "heartbeat" in r["reason"] for r in rows),
              "%s supervisor, daemon killed: %d spoofs and replays at 200 Hz over 2 s, only STOP (%s)" %
              (name, k, sorted(set(r["reason"][:50] for r in rows))))
        check(q.poll() is None, "%s supervisor still running" % name)
        q.terminate()
        q.wait(timeout=10)
    rx.close()
    # A forged success ack against the daemon's real refusal of a set_payload.
    # The status of the daemon started now, not of the one killed above (its
    # command socket is open before its first status).
    sub.status.clear()
    p = start(d, cfg)
    check(wait_status(sub), "the daemon again (commands on, signing)")
    forge = lcmwire.Receiver(URL)
    forged = []

    def on_cmd(ch, data):
        try:
            c = command_t.decode(data)
        except Exception:
            return
        if not c.client.startswith("cell-"):
            return
        a = ack_t()
        a.utime, a.seq, a.client, a.command, a.success = time.time_ns() // 1000, c.seq, c.client, c.command, True
        a.reason, a.values, a.sig = "ok", [2.0, 0.0, 0.0, 0.05], b""
        a.nvalues = len(a.values)
        tx.publish("CONTACTD_ACK", a.encode())   # at once: before the daemon can answer
        forged.append(c.seq)

    forge.subscribe("CONTACTD_COMMAND", on_cmd)
    runs = 10
    for name, cmd in (("C", [BIN + "/contactd-supervisor-example"]),
                      ("Python", [dh.sys.executable, "tools/examples/supervisor.py"])):
        refused = believed = 0
        for run in range(runs):
            q = subprocess.Popen(cmd + ["--url", URL, "--pubkey", pub, "--key", key, "--client", "cell-%s-%d" % (name, run),
                                        "--json", "--heartbeat-ms", "5000"],
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            while not q.stderr.readline().startswith("ready"):
                pass
            q.stdin.write("grasp part_2kg\n")
            q.stdin.flush()
            # Until the supervisor has decided on the answer, the forger
            # answering every command at once meanwhile. The bound only ends
            # a hung run: a loaded bed has taken more than 8 s to answer.
            import select as sel
            rows, buf, end = [], "", time.monotonic() + 60
            while time.monotonic() < end:
                r, _, _ = sel.select([q.stdout.fileno(), forge.sock], [], [], 0.05)
                if forge.sock in r:
                    forge.handle()
                if q.stdout.fileno() in r:
                    chunk = os.read(q.stdout.fileno(), 65536).decode()
                    if not chunk:
                        break
                    buf += chunk
                    *done, buf = buf.split("\n")
                    for line in done:
                        try:
                            rows.append(json.loads(line))
                        except ValueError:
                            pass
                if any("payload" in x for x in rows) and any("set_payload refused" in x.get("reason", "")
                                                             for x in rows):
                    break
            q.terminate()
            q.communicate(timeout=10)
            acks = [r for r in rows if "payload" in r]
            stops = [r for r in rows if r.get("decision") == "STOP" and "set_payload refused" in r.get("reason", "")]
            believed += any(r["success"] for r in acks)
            ok = bool(acks and not acks[0]["success"] and stops)
            refused += ok
            if not ok:
                st = sub.latest()
                print("%s supervisor, run %d: acks %s, stops %s, last rows %s; the daemon: %s" %
                      (name, run, acks, stops, rows[-4:], st and (st.state_name, st.commands_received,
                                                                 st.commands_rejected, st.last_accepted,
                                                                 st.last_refused, st.commands_rate_limited,
                                                                 st.commands_replayed)))
        check(believed == 0 and refused == runs,
              "%s supervisor: the forged success ack beat the real refusal in %d of %d runs; the refusal stopped "
              "the cell in %d" % (name, believed, runs, refused))
    check(len(forged) >= 2 * runs, "a forged ack went out for each command (%d)" % len(forged))
    forge.close()
    check(stop(p, d) == 0, "exits 0")
    sub.close()


def send_error_frame(iface, err_class):
    """An error frame written to a CAN socket, as any process on the host can."""
    CAN_ERR_FLAG = 0x20000000
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind((iface,))
    s.send(struct.pack("=IB3x8s", CAN_ERR_FLAG | err_class, 8, bytes(8)))
    s.close()


def mode_busoff(d):
    CAN_ERR_BUSOFF = 0x40
    sub = Sub()
    cfg = config(d)
    p = start(d, cfg)
    check(wait_status(sub), "status from the daemon")
    sc = dh.scenario("contact_ee", d)
    rp = subprocess.Popen([BIN + "/contactd-replay", os.path.join(sc, "can.log"), "vcan0=vcan0", "vcan1=vcan1",
                           "vcan2=vcan2", "vcan3=vcan3", "--quiet"])
    # Once can0's data flows, a forged bus-off report on it, three times.
    t = time.monotonic() + 30
    while time.monotonic() < t:
        s = sub.latest()
        if s is not None and s.bus_frames[0] > 500:
            break
        time.sleep(0.05)
    for _ in range(3):
        send_error_frame("vcan0", CAN_ERR_BUSOFF)
        time.sleep(0.3)
    rp.wait()
    time.sleep(1.0)
    s = sub.latest()
    names = list(s.bus_names) if s else []
    i = names.index("can0") if "can0" in names else 0
    check(s is not None and s.bus_state[i] == "error-active" and s.bus_off_refuted[i] == 3,
          "a forged bus-off on can0 while its data flows: not believed (state %s, %s refuted)" %
          (s.bus_state[i] if s else None, s.bus_off_refuted[i] if s else None))
    check(s is not None and all(s.bus_off_refuted[k] == 0 for k in range(len(names)) if k != i),
          "no other bus touched")
    # Negative control: the same report with nothing after it is believed.
    send_error_frame("vcan1", CAN_ERR_BUSOFF)
    time.sleep(1.0)
    s = sub.latest()
    j = names.index("can1") if "can1" in names else 1
    check(s is not None and s.bus_state[j] == "bus-off" and s.bus_off_refuted[j] == 0,
          "negative control: the same report on a silent can1 is believed (state %s)" %
          (s.bus_state[j] if s else None))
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
        # Started is READY on the notify socket, however long the loaded bed
        # takes to get there (a fixed 3 s wait once stopped it before it had
        # said anything); the bound only ends a hang.
        notify = dh.Notify(d)
        env = dict(os.environ, NOTIFY_SOCKET=notify.path)
        p = subprocess.Popen([BIN + "/contactd", "--config", net], stderr=subprocess.PIPE, text=True, env=env)
        ready = notify.wait_for("READY=1", 120)
        notify.close()
        check(ready and p.poll() is None, "with lcm.network: true it starts (READY)")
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
    fn = {"datagrams": mode_datagrams, "commands": mode_commands, "exposure": mode_exposure, "wire": mode_wire, "spoof": mode_spoof, "busoff": mode_busoff,
          "wire-open": mode_wire_open,
          "signals": mode_signals}.get(mode)
    if not fn:
        sys.exit(__doc__)
    sys.path.insert(0, "tools/examples")
    with tempfile.TemporaryDirectory(prefix="cdd-sec-") as d:
        PUBKEY.append(dh.bed_public_key(d))
        fn(d)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
