"""The example supervisors (C and Python) against the documented policy
(docs/supervisor.md): synthetic contacts_t messages are published, and each
supervisor's decisions must be the ones written down here by hand from the
policy table. Then the heartbeat contract: no contacts_t at the start or for
longer than the timeout is STOP, and so is any state but RUNNING. Crafted
datagrams on the channel (the 0xFFFFFFFF string length, a count of 2^31-1)
are refused by both, which keep going. Then that they believe only contactd:
this script signs as the daemon does (a key pair of contactd-keygen's), and
an unsigned message, one signed with another key or for another channel, a
replayed one, a stale one are each a STOP held for --distrust-ms, while
--unsigned (the negative control) takes the same unsigned message.

  check_supervisor.py C_BINARY PY_SCRIPT PYTHON URL

Needs an LCM network (a private net namespace, ttl=0)."""
import json
import math
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
from contactd import status_t  # noqa: E402

cbin, pyscript, python, url = sys.argv[1:5]
CH = "T_SUP_CONTACTS"
KEYS = tempfile.mkdtemp(prefix="cdt-sup-")
SIGNER = fx.Signer(KEYS)
OTHER = fx.Signer(KEYS, name="other.key")


def signed(msg, instance=1, utime=None, signer=SIGNER, channel=CH):
    """msg as contactd would send it now."""
    msg.instance = instance
    msg.utime = fx.now_us() if utime is None else utime
    return signer.signed(channel, msg)
P = [0.3, 0.1, 0.5]


def c(seg, mag, direction=(0.6, 0.0, -0.8), link="panda_link4"):
    return fx.contact(seg, link, P, [mag * d for d in direction])


# (message, decision, deciding segment, |f|) -- expectations from the table:
#   base_ft 0/60, ui_ft 150/150, ee_ft 20/80 (comply below / stop at), unknown -> STOP,
#   FAULT -> STOP, suppressed -> STOP, nothing -> NONE; most severe wins, first on ties.
SCRIPT = [
    (fx.contacts(1, []), "NONE", "", 0.0),
    (fx.contacts(2, [c("ee_ft", 10)]), "COMPLY", "ee_ft", 10.0),
    (fx.contacts(3, [c("ee_ft", 50)]), "RETRACT", "ee_ft", 50.0),
    (fx.contacts(4, [c("ee_ft", 90)]), "STOP", "ee_ft", 90.0),
    (fx.contacts(5, [c("base_ft", 30, (0, 1, 0))]), "RETRACT", "base_ft", 30.0),
    (fx.contacts(6, [c("base_ft", 70)]), "STOP", "base_ft", 70.0),
    (fx.contacts(7, [c("ui_ft", 100)]), "COMPLY", "ui_ft", 100.0),
    (fx.contacts(8, [c("ui_ft", 160)]), "STOP", "ui_ft", 160.0),
    (fx.contacts(9, [c("ui_ft", 100), c("ee_ft", 50), c("base_ft", 10)]), "RETRACT", "ee_ft", 50.0),
    (fx.contacts(10, [c("wrist_ft", 1)]), "STOP", "wrist_ft", 1.0),
    (fx.contacts(11, [], state=status_t.STATE_FAULT), "STOP", "", 0.0),
    (fx.contacts(12, [], suppressed=["ui_ft"]), "STOP", "", 0.0),
    (fx.contacts(13, [], state=status_t.STATE_DEGRADED), "STOP", "", 0.0),
    (fx.contacts(14, []), "NONE", "", 0.0),
]
# Without --every only changes are printed: ticks 10..13 are all STOP.
CHANGES = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 14]


def crafted():
    """contacts_t datagrams that crashed the supervisors: a suppressed string of
    length 0xFFFFFFFF, and ncontacts 2^31-1 with nothing behind it."""
    import struct
    h = fx.contacts(0, []).encode()[:8]
    head = h + struct.pack(">qqqbq", 1, 2, 3, 1, 0)
    return [head + struct.pack(">iI", 1, 0xFFFFFFFF) + b"x\0",
            head + struct.pack(">ii", 0, 0x7FFFFFFF)]

failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


common = ["--url", url, "--channel", CH, "--json", "--heartbeat-ms", "20000", "--pubkey", SIGNER.pub]
procs = {
    "C --every": [cbin] + common + ["--every", "--count", str(len(SCRIPT))],
    "C": [cbin] + common + ["--count", str(len(SCRIPT))],
    "Python --every": [python, pyscript] + common + ["--every", "--count", str(len(SCRIPT))],
    "Python": [python, pyscript] + common + ["--count", str(len(SCRIPT))],
}
running = {k: subprocess.Popen(v, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
           for k, v in procs.items()}
try:
    for name, p in running.items():
        line = p.stderr.readline()
        check(line.startswith("ready"), f"{name}: ready ({line.strip()!r})")
    lc = lcm.LCM(url)
    time.sleep(0.2)
    for i, (msg, *_) in enumerate(SCRIPT):
        if i == 3:   # a message of another type, and crafted ones: refused by both
            lc.publish(CH, b"\x00\x01not contacts_t")
            for d in crafted():
                lc.publish(CH, d)
            time.sleep(0.03)
        lc.publish(CH, signed(msg))
        time.sleep(0.03)
    outs = {}
    for name, p in running.items():
        try:
            out, err = p.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
        check(p.returncode == 0, f"{name}: exits 0 after {len(SCRIPT)} messages (got {p.returncode}, {err.strip()!r})")
        check(("refused" in err and "(" in err) if name.startswith("C") else err.count("not a contacts_t") >= 3,
              f"{name}: the junk and crafted datagrams were refused and said so")
        outs[name] = [json.loads(x) for x in out.splitlines() if x.strip()]
finally:
    for p in running.values():
        if p.poll() is None:
            p.kill()

for name, rows in outs.items():
    want = SCRIPT if "--every" in name else [s for s in SCRIPT if s[0].tick in CHANGES]
    check(len(rows) == len(want), f"{name}: {len(want)} decisions printed (got {len(rows)})")
    for row, (msg, dec, seg, mag) in zip(rows, want):
        ok = (row["tick"] == msg.tick and row["decision"] == dec and row["segment"] == seg
              and abs(row["force"] - mag) < 1e-9)
        if dec == "RETRACT":
            k = [x for x in msg.contacts if x.segment == seg][0]
            n = math.sqrt(sum(v * v for v in k.force_base))
            ok = ok and all(abs(a - b / n) < 1e-9 for a, b in zip(row["direction"], k.force_base))
        else:
            ok = ok and row["direction"] == [0, 0, 0]
        check(ok, f"{name}: tick {msg.tick} -> {dec} {seg} {mag:g} N (got {row['decision']} "
                  f"{row['segment']} {row['force']:g} N dir {row['direction']}: {row['reason']})")

# The two implementations agree on the reasons too.
a, b = outs.get("C --every", []), outs.get("Python --every", [])
check([r["reason"] for r in a] == [r["reason"] for r in b], "C and Python give the same reasons")

# The heartbeat. A timeout of 1 s (the bed's scheduling can stall for 100 ms):
# nothing at the start -> STOP; messages every 20 ms -> NONE; a 3 s silence ->
# STOP; messages again -> NONE.
HB = ["--url", url, "--channel", CH, "--json", "--heartbeat-ms", "1000", "--pubkey", SIGNER.pub]
hb = {"C": [cbin] + HB, "Python": [python, pyscript] + HB}
running = {k: subprocess.Popen(v, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k, v in hb.items()}
try:
    for name, p in running.items():
        p.stderr.readline()
    lc = lcm.LCM(url)
    time.sleep(1.6)
    for phase in range(2):
        for k in range(25):
            lc.publish(CH, signed(fx.contacts(100 * (phase + 1) + k, [])))
            time.sleep(0.02)
        if phase == 0:
            time.sleep(3.0)
    time.sleep(0.3)
    for p in running.values():
        p.terminate()
    for name, p in running.items():
        out, err = p.communicate(timeout=15)
        rows = [json.loads(x) for x in out.splitlines() if x.strip()]
        got = [(r["decision"], "heartbeat" in r["reason"] or "no contacts_t" in r["reason"]) for r in rows]
        want = [("STOP", True), ("NONE", False), ("STOP", True), ("NONE", False)]
        check(got == want, f"{name}: heartbeat: STOP at start, NONE, STOP when lost, NONE again (got {rows})")
finally:
    for p in running.values():
        if p.poll() is None:
            p.kill()

# Only contactd's messages: each kind of impostor is a STOP (held 300 ms),
# contactd's own afterwards NONE again; the replay is of a message already
# taken. --unsigned, the negative control, believes the unsigned one.
SP = ["--url", url, "--channel", CH, "--json", "--heartbeat-ms", "20000", "--every", "--distrust-ms", "300",
      "--max-skew-ms", "3000"]
sp = {"C": [cbin] + SP + ["--pubkey", SIGNER.pub], "Python": [python, pyscript] + SP + ["--pubkey", SIGNER.pub],
      "C --unsigned": [cbin] + SP + ["--unsigned"], "Python --unsigned": [python, pyscript] + SP + ["--unsigned"]}
running = {k: subprocess.Popen(v, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k, v in sp.items()}
try:
    for name, p in running.items():
        line = p.stderr.readline()
        if "--unsigned" in name:
            line = p.stderr.readline() if "unchecked" in line else line
    lc = lcm.LCM(url)
    time.sleep(0.3)
    steps = []   # (what, bytes, expected decision, reason fragment, expected with --unsigned)
    t = 200
    kept = signed(fx.contacts(t + 1, []), instance=5)
    plan = [("contactd's", kept, "NONE", "no contact", "NONE"),
            ("unsigned", fx.contacts(t + 2, [], ).encode(), "STOP", "not signed", "NONE")]
    for what, data, want, frag, want_u in plan:
        steps.append((what, want, frag, want_u))
        lc.publish(CH, data)
        time.sleep(0.05)
    # Within the 300 ms: contactd's own message is held at STOP.
    lc.publish(CH, signed(fx.contacts(t + 3, []), instance=5))
    steps.append(("contactd's within the distrust", "STOP", "not from contactd within", "NONE"))
    time.sleep(0.45)
    rest = [("contactd's after it", signed(fx.contacts(t + 4, []), instance=5), "NONE", "no contact", "NONE"),
            ("another key's", signed(fx.contacts(t + 5, []), instance=5, signer=OTHER), "STOP", "signature not contactd",
             "NONE"),
            ("replayed", kept, "STOP", "replayed", "NONE"),
            ("stale", signed(fx.contacts(t + 6, []), instance=5, utime=fx.now_us() - 5000000), "STOP", "too old", "NONE"),
            ("signed for another channel", signed(fx.contacts(t + 7, []), instance=5, channel="CONTACTD_STATUS"), "STOP",
             "signature not contactd", "NONE")]
    for what, data, want, frag, want_u in rest:
        time.sleep(0.45)
        lc.publish(CH, data)
        steps.append((what, want, frag, want_u))
    time.sleep(0.5)
    for p in running.values():
        p.terminate()
    for name, p in running.items():
        out, err = p.communicate(timeout=15)
        rows = [json.loads(x) for x in out.splitlines() if x.strip()]
        unsigned = "--unsigned" in name
        got = [(r["decision"], r["reason"]) for r in rows]
        want = [(w_u if unsigned else w, None if unsigned else f) for _, w, f, w_u in steps]
        ok = len(got) == len(want) and all(g[0] == w[0] and (w[1] is None or w[1] in g[1]) for g, w in zip(got, want))
        check(ok, f"{name}: {', '.join(s[0] + ' -> ' + (s[3] if unsigned else s[1]) for s in steps)} (got {got})")
finally:
    for p in running.values():
        if p.poll() is None:
            p.kill()
# No public key and not --unsigned: refused at the start, with the remedy.
for name, cmd in (("C", [cbin, "--url", url]), ("Python", [python, pyscript, "--url", url])):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=30, env={**os.environ, "CONTACTD_CONFIG": ""})
    check(p.returncode == 1 and "no public key" in p.stderr and "contactd-keygen" in p.stderr,
          f"{name}: no public key: refuses to start and says how to get one ({p.stderr.strip()[-120:]!r})")

# A rule given on the command line replaces the default one.
p = subprocess.run([cbin, "--rule", "ee_ft=100,200", "--rule", "bad"], capture_output=True, text=True)
check(p.returncode == 1 and "rule 'bad'" in p.stderr, f"C: malformed --rule refused ({p.stderr.strip()!r})")
p = subprocess.run([python, pyscript, "--rule", "ee_ft=9,1"], capture_output=True, text=True)
check(p.returncode != 0 and "rule 'ee_ft=9,1'" in p.stderr, f"Python: inverted --rule refused ({p.stderr.strip()[-80:]!r})")

print("supervisor: %d failures" % len(failures))
sys.exit(1 if failures else 0)
