"""The tools on real daemon output: contactd-sim generates the single tool
contact (tests/scenarios/contact_ee.yaml, first 0.9 s), contactd --replay
turns it into an LCM log, lcm-logplayer plays that log onto the LCM network.

- contactd-monitor (live --json): every status, residual and contacts message
  it shows equals, field by field, the log's message of the same tick.
- both example supervisors (--every --json, rule ee_ft=8,12 so the ~12.4 N
  push crosses both limits): every decision they print equals the policy of
  docs/supervisor.md applied here to the log's message of that tick.
UDP may drop datagrams at 8 kHz; what is printed must be right, and enough
must arrive to show both decisions.

  check_realdata.py PYTHON URL"""
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
from contactd import contacts_t, residual_t, status_t  # noqa: E402

python, url = sys.argv[1:3]
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


tmp = tempfile.mkdtemp(prefix="cdt_real_")
r = subprocess.run(["build/bin/contactd-sim", "tests/scenarios/contact_ee.yaml", "--out", tmp, "--no-samples",
                    "--duration", "0.9"], capture_output=True, text=True)
check(r.returncode == 0, f"contactd-sim ({r.stderr.strip()[-200:]!r})")
log = os.path.join(tmp, "off.lcm")
r = subprocess.run(["build/bin/contactd", "--config", "config/rig.yaml", "--replay", os.path.join(tmp, "can.log"),
                    "--lcm-log", log], capture_output=True, text=True)
check(r.returncode == 0, f"contactd --replay ({r.stderr.strip()[-200:]!r})")

# The log, by kind and tick.
by = {"CONTACTD_STATUS": {}, "CONTACTD_RESIDUAL": {}, "CONTACTD_CONTACTS": {}}
types = {"CONTACTD_STATUS": status_t, "CONTACTD_RESIDUAL": residual_t, "CONTACTD_CONTACTS": contacts_t}
ev_log = lcm.EventLog(log, "r")
for ev in ev_log:
    if ev.channel in by:
        m = types[ev.channel].decode(ev.data)
        by[ev.channel].setdefault(m.tick, []).append(m)
ev_log.close()
ncon = sum(len(v) for v in by["CONTACTD_CONTACTS"].values())
check(ncon > 100, f"the log holds contacts messages ({ncon})")

# The policy, from the table in docs/supervisor.md, with ee_ft overridden to 8/12.
RULES = {"base_ft": (0.0, 60.0), "ui_ft": (150.0, 150.0), "ee_ft": (8.0, 12.0)}
RANK = {"NONE": 0, "COMPLY": 1, "RETRACT": 2, "STOP": 3}


def expected(m):
    best, seg = "NONE", ""
    for k in m.contacts:
        f = math.sqrt(sum(x * x for x in k.force_base))
        rule = RULES.get(k.segment)
        d = "STOP" if rule is None or f >= rule[1] else "RETRACT" if f >= rule[0] else "COMPLY"
        if RANK[d] > RANK[best]:
            best, seg = d, k.segment
    if best != "STOP" and (m.nsuppressed > 0 or m.state != status_t.STATE_RUNNING):
        best, seg = "STOP", ""
    return best, seg


want = {t: expected(ms[-1]) for t, ms in by["CONTACTD_CONTACTS"].items()}
kinds = {d for d, _ in want.values()}
check({"RETRACT", "STOP"} <= kinds, f"the data exercises the rule (decisions {sorted(kinds)})")

# The log is played at a quarter of real time by lcm-logplayer, whose gaps are
# not the daemon's: the heartbeat timeout is taken out of this policy check
# (check_supervisor.py tests it).
# A recorded log played back: its messages are old (and unsigned offline),
# so the supervisors take them unchecked (--unsigned; never on a cell).
sup_args = ["--unsigned", "--url", url, "--channel", "CONTACTD_CONTACTS", "--json", "--every", "--rule", "ee_ft=8,12",
            "--heartbeat-ms", "60000"]
# stdout to files: a full pipe would stall a supervisor and drop what it has not read
sup_out = {n: open(os.path.join(tmp, n + ".out"), "w+") for n in ("C", "Python")}
procs = {"C": subprocess.Popen(["build/bin/contactd-supervisor-example"] + sup_args, stdout=sup_out["C"],
                               stderr=subprocess.PIPE, text=True),
         "Python": subprocess.Popen([python, "tools/examples/supervisor.py"] + sup_args, stdout=sup_out["Python"],
                                    stderr=subprocess.PIPE, text=True)}
for name, p in procs.items():
    line = p.stderr.readline()
    while line and not line.startswith("ready"):   # (--unsigned says what it means first)
        line = p.stderr.readline()
    check(line.startswith("ready"), f"{name} supervisor ready ({line.strip()!r})")
mon = subprocess.Popen(["build/bin/contactd-monitor", "--url", url, "--json", "--interval", "0.1"],
                       stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
rows = []
reader = threading.Thread(target=lambda: [rows.append(json.loads(x)) for x in mon.stdout if x.strip()], daemon=True)
reader.start()
time.sleep(0.5)
# Every subscriber of a multicast group receives all of its datagrams, whatever
# channels it asked for: the whole log (8 kHz residuals) for the monitor, then
# the contacts alone at a quarter of real time for the supervisors.
r = subprocess.run(["lcm-logplayer", "-l", url, log], capture_output=True, text=True)
check(r.returncode == 0, f"lcm-logplayer, whole log ({r.stderr.strip()[-120:]!r})")
r = subprocess.run(["lcm-logplayer", "-l", url, "-s", "0.25", "-e", "^CONTACTD_CONTACTS$", log],
                   capture_output=True, text=True)
check(r.returncode == 0, f"lcm-logplayer, contacts at 0.25x ({r.stderr.strip()[-120:]!r})")
time.sleep(1.0)
outs = {}
for name, p in list(procs.items()) + [("monitor", mon)]:
    p.send_signal(signal.SIGTERM)
    try:
        p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
    if name in sup_out:
        sup_out[name].seek(0)
        outs[name] = sup_out[name].read()
        sup_out[name].close()
reader.join(timeout=5)

for name in ("C", "Python"):
    got = [json.loads(x) for x in outs[name].splitlines() if x.strip()]
    wrong = [g for g in got if want.get(g["tick"], ("?", ""))[0] != g["decision"]
             or (g["segment"] != want[g["tick"]][1])]
    seen = {g["decision"] for g in got}
    check({"RETRACT", "STOP"} <= seen, f"{name}: {len(got)} of {len(want)} contacts messages decided"
          f" (twice over: whole log, then contacts alone), both RETRACT and STOP among them ({sorted(seen)})")
    check(not wrong, f"{name}: every decision follows the policy" + ("" if not wrong else f": {wrong[:3]}"))

kinds_cmp = (("status", "CONTACTD_STATUS"), ("residual", "CONTACTD_RESIDUAL"), ("contacts", "CONTACTD_CONTACTS"))
compared = {k: 0 for k, _ in kinds_cmp}
diffs = []
for row in rows:
    for key, ch in kinds_cmp:
        js = row.get(key)
        if not js:
            continue
        cands = by[ch].get(js["tick"], [])
        if not any(not fx.compare(m, js) for m in cands):
            diffs.append(f"{key} tick {js['tick']}: " + ("; ".join(fx.compare(cands[-1], js, key)[:3]) if cands else
                                                          "no such tick in the log"))
        compared[key] += 1
check(all(n > 0 for n in compared.values()), f"monitor showed every kind ({compared})")
check(not diffs, "every message the monitor showed equals the log's" + ("" if not diffs else f": {diffs[:3]}"))

print("real data: %d failures" % len(failures))
if not failures:
    subprocess.run(["rm", "-rf", tmp])
else:
    print("left", tmp)
sys.exit(1 if failures else 0)
