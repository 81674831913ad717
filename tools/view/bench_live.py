"""The measuring half of tools/view/bench_live.sh (runs in its namespace)."""
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.request

out = sys.argv[1]
URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
tmp = tempfile.mkdtemp(prefix="cdt_bench_view_")
subprocess.run(["build/bin/contactd-sim", "tests/scenarios/multi_contact.yaml", "--out", tmp, "--no-samples"],
               check=True, capture_output=True)
log = os.path.join(tmp, "full.lcm")
subprocess.run(["build/bin/contactd", "--config", "config/rig.yaml", "--replay", os.path.join(tmp, "can.log"),
                "--lcm-log", log], check=True, capture_output=True)


def cpu_s(pid):
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


view = subprocess.Popen(["build/bin/contactd-view", "--live", "--url", URL, "--port", "0"],
                        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
base = re.search(r"open (http://\S+)", view.stdout.readline() + view.stdout.readline()).group(1)
rec = os.path.join(tmp, "rec.lcm")
logger = subprocess.Popen(["/usr/bin/lcm-logger", "-q", "-f", f"--lcm-url={URL}", rec])
# a page that follows the stream, as a browser would
stream = urllib.request.urlopen(base + "api/live", timeout=30)
time.sleep(1.0)
c0 = {"view": cpu_s(view.pid), "logger": cpu_s(logger.pid)}
t0 = time.monotonic()
subprocess.run(["/usr/bin/lcm-logplayer", "-l", URL, log], check=True, stdout=subprocess.DEVNULL)
wall = time.monotonic() - t0
time.sleep(0.5)
c1 = {"view": cpu_s(view.pid), "logger": cpu_s(logger.pid)}
state = json.load(urllib.request.urlopen(base + "api/state", timeout=10))
stream.close()
view.terminate()
logger.terminate()
view.wait(10)
logger.wait(10)
played = {"residual": 0, "contacts": 0, "status": 0, "events": 0}
import lcm  # noqa: E402
for ev in lcm.EventLog(log, "r"):
    k = {"CONTACTD_RESIDUAL": "residual", "CONTACTD_CONTACTS": "contacts", "CONTACTD_STATUS": "status",
         "CONTACTD_EVENTS": "events"}.get(ev.channel)
    if k:
        played[k] += 1
recorded = sum(1 for _ in lcm.EventLog(rec, "r"))
cpu = {k: c1[k] - c0[k] for k in c0}
model = open("/proc/cpuinfo").read().split("model name")[1].split(":", 1)[1].split("\n")[0].strip()
share = {k: state["received"].get(k, 0) / played[k] if played.get(k) else None for k in played}
res = {"cpu": model, "played_messages": played, "played_wall_s": wall,
       "view": {"cpu_s": cpu["view"], "core_share": cpu["view"] / wall, "received": state["received"],
                "share": share, "share_min_contacts_status": min(share["contacts"], share["status"]),
                "batches_sent": state["batches_sent"]},
       "lcm_logger": {"cpu_s": cpu["logger"], "core_share": cpu["logger"] / wall, "recorded": recorded},
       "view_over_logger_cpu": cpu["view"] / cpu["logger"] if cpu["logger"] > 0 else None}
json.dump(res, open(out, "w"), indent=1)
tot = sum(played.values())
print(f"view live: {tot} messages played in {wall:.2f} s ({played['residual']} residuals at "
      f"{played['residual'] / wall:.0f}/s) on {model}")
print(f"  contactd-view --live: {cpu['view']:.2f} s CPU ({100 * cpu['view'] / wall:.0f}% of a core), took "
      + ", ".join(f"{state['received'].get(k, 0)} of {played[k]} {k}" for k in played)
      + f"; sent {state['batches_sent']} batches to one page")
print(f"  lcm-logger:           {cpu['logger']:.2f} s CPU ({100 * cpu['logger'] / wall:.0f}% of a core), recorded "
      f"{recorded} of {tot}")
print(f"  ratio view / lcm-logger CPU: {res['view_over_logger_cpu']:.2f}" if res["view_over_logger_cpu"] else "")
