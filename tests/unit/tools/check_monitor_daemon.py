"""contactd-monitor against the real daemon, live on the CAN bed's buses with
no traffic: the snapshot must describe the configuration the daemon was
started with (read here independently with PyYAML), and the daemon's final
status on SIGTERM must reach a monitor that is watching.

  check_monitor_daemon.py MONITOR DAEMON CONFIG"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

import yaml

monitor, daemon, config = sys.argv[1:4]
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


cfg = yaml.safe_load(open(config))
want_buses = [b["name"] for b in cfg["buses"]]
want_sensors = [s["name"] for s in cfg["model"]["sensors"]]
err = tempfile.NamedTemporaryFile("w+", suffix=".err", delete=False)
d = subprocess.Popen([daemon, "--config", config], stderr=err, stdout=subprocess.DEVNULL)
live = None
try:
    for _ in range(100):
        time.sleep(0.1)
        if d.poll() is not None or "publishing on" in open(err.name).read():
            break
    check(d.poll() is None, "contactd runs: " + open(err.name).read().strip().splitlines()[-1:][0]
          if open(err.name).read().strip() else "contactd runs")
    p = subprocess.run([monitor, "--config", config, "--once", "--json", "--timeout", "15"],
                       capture_output=True, text=True, timeout=60)
    js = json.loads(p.stdout.splitlines()[0]) if p.stdout.strip() else {}
    s = js.get("status") or {}
    check(p.returncode == 0 and bool(s), f"--once: a complete snapshot from the daemon (rc {p.returncode}, {p.stderr.strip()!r})")
    check(s.get("bus_names") == want_buses, f"bus names {s.get('bus_names')} == configuration's {want_buses}")
    check(s.get("sensor_names") == want_sensors, f"sensor names {s.get('sensor_names')} == {want_sensors}")
    check(s.get("rate_hz") == float(cfg["observer"]["rate_hz"]), f"rate {s.get('rate_hz')} Hz")
    check(s.get("state_name") in ("INIT", "FAULT") and all(f == 0 for f in s.get("bus_frames", [1])),
          f"no traffic: state {s.get('state_name')}, frames {s.get('bus_frames')}")
    # watch across the shutdown: wait (no clock limit asserted, only a generous
    # give-up) until the live view shows the daemon, stop it, wait for STOPPED
    live = subprocess.Popen([monitor, "--config", config, "--json", "--interval", "0.2"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    rows = []
    reader = threading.Thread(target=lambda: [rows.append(json.loads(x)) for x in live.stdout if x.strip()],
                              daemon=True)
    reader.start()

    def wait_for(pred, give_up=30.0):
        t = time.monotonic()
        while time.monotonic() - t < give_up:
            if rows and pred(rows[-1].get("status") or {}):
                return True
            time.sleep(0.1)
        return False

    check(wait_for(lambda st: st.get("state_name") in ("INIT", "FAULT")), "the live view shows the running daemon")
    d.send_signal(signal.SIGTERM)
    rc = d.wait(timeout=30)
    check(rc == 0, f"contactd exits 0 on SIGTERM (got {rc})")
    check(wait_for(lambda st: st.get("state_name") == "STOPPED"),
          f"the live view then shows its final STOPPED status (last: {(rows[-1].get('status') or {}).get('state_name') if rows else None})")
    live.send_signal(signal.SIGTERM)
    live.wait(timeout=10)
finally:
    if d.poll() is None:
        d.kill()
    if live and live.poll() is None:
        live.kill()
    os.unlink(err.name)
print("monitor vs daemon: %d failures" % len(failures))
sys.exit(1 if failures else 0)
