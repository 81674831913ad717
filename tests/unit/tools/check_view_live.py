"""contactd-view --live while the demo's live part runs (tools/demo/live.sh
on tests/scenarios/multi_contact.yaml, first 2.2 s: the three contacts),
inside the CAN bed. The view's event stream (/api/live, what its page
receives) is read here; every residual frame and contacts message in it must
equal contactd-logger's record of the same tick, and the contacts must be there.

  check_view_live.py URL"""
import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
from contactd import contacts_t, residual_t  # noqa: E402

url = sys.argv[1]
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


work = os.path.join(fx.REPO, "build", "view-hil")
shutil.rmtree(work, ignore_errors=True)
scen, out = os.path.join(work, "multi_contact"), os.path.join(work, "live")
r = subprocess.run(["build/bin/contactd-sim", "tests/scenarios/multi_contact.yaml", "--out", scen, "--no-samples",
                    "--duration", "2.2"], capture_output=True, text=True)
check(r.returncode == 0, f"contactd-sim ({r.stderr.strip()[-200:]!r})")

view = subprocess.Popen(["build/bin/contactd-view", "--live", "--url", url, "--port", "0"],
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
base = None
for _ in range(200):
    line = view.stdout.readline()
    m = re.search(r"open (http://\S+)", line or "")
    if m:
        base = m.group(1)
        break
    if not line:
        break
check(base is not None, f"contactd-view --live serves ({base})")
batches = []


def read_events():
    try:
        with urllib.request.urlopen(base + "api/live", timeout=120) as s:
            for raw in s:
                line = raw.decode().strip()
                if line.startswith("data: "):
                    batches.append(json.loads(line[6:]))
    except Exception as e:   # the view was stopped
        batches.append({"end": str(e)})


if base:
    threading.Thread(target=read_events, daemon=True).start()
    time.sleep(0.5)
os.makedirs(out, exist_ok=True)
# Its output goes to a file: the processes it starts in the background hold
# their copy of a pipe open after it ends.
with open(os.path.join(work, "live.out"), "w") as fh:
    live = subprocess.Popen(["tools/demo/live.sh", scen, out], stdout=fh, stderr=subprocess.STDOUT)
    try:
        rc = live.wait(timeout=240)
    except subprocess.TimeoutExpired:
        live.kill()
        rc = "killed after 240 s"
with open(os.path.join(work, "live.out")) as fh:
    print("\n".join("  | " + x for x in fh.read().strip().splitlines()[-12:]))
check(rc == 0, f"the demo's live part ran (exit {rc})")
time.sleep(1.0)
state = json.load(urllib.request.urlopen(base + "api/state", timeout=10)) if base else {}
view.terminate()
try:
    view.wait(10)
except subprocess.TimeoutExpired:
    view.kill()

res, con = {}, {}
log_path = os.path.join(out, "live.lcm")
if os.path.exists(log_path):
    ev_log = lcm.EventLog(log_path, "r")
    for ev in ev_log:
        if ev.channel == "CONTACTD_RESIDUAL":
            m = residual_t.decode(ev.data)
            res[m.tick] = m
        elif ev.channel == "CONTACTD_CONTACTS":
            m = contacts_t.decode(ev.data)
            con[m.tick] = m
    ev_log.close()
check(len(res) > 0, f"contactd-logger recorded the live run ({len(res)} residuals, {len(con)} contacts messages)")
frames = [f for b in batches if "frames" in b for f in b["frames"]]
cmsgs = [c for b in batches if "contacts" in b for c in b["contacts"]]
rcv = state.get("received", {})
check(len(frames) > 20 and rcv.get("status", 0) > 0,
      f"the view streamed {len(frames)} residual frames and {len(cmsgs)} contacts messages "
      f"in {len(batches)} batches (its subscriber received {rcv})")
# Both listen on the same group, and in the user-mode kernel's one slow CPU
# either may miss datagrams (the logger there records only part of them):
# what both have must be equal, and there must be enough of it.
both = [f for f in frames if f["tick"] in res]
same = all(f["q"] == list(res[f["tick"]].q) and f["joint_residual"] == list(res[f["tick"]].joint_residual)
           for f in both)
check(len(both) >= 20 and same,
      f"residual frames equal contactd-logger's of the same tick ({len(both)} of {len(frames)} compared)")
bothc = [c for c in cmsgs if c["tick"] in con]
samec = all([(k["segment"], k["link"], k["point_base"], k["force_base"]) for k in c["contacts"]] ==
            [(k.segment, k.link, list(k.point_base), list(k.force_base)) for k in con[c["tick"]].contacts]
            for c in bothc)
segs = sorted({k["segment"] for c in cmsgs for k in c["contacts"]})
logsegs = sorted({k.segment for m in con.values() for k in m.contacts})
check(len(bothc) >= 20 and samec, f"contacts messages equal contactd-logger's of the same tick ({len(bothc)} of {len(cmsgs)} compared)")
check(segs and segs == logsegs, f"the view saw contacts on {segs} (contactd-logger: {logsegs})")
print(f"view live: {0 if failures else 1} passed, {1 if failures else 0} failed")
sys.exit(1 if failures else 0)
