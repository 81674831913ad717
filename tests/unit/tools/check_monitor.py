"""contactd-monitor against messages published here with the Python LCM
bindings (an encoder independent of the monitor's C decoder):

  check_monitor.py MONITOR URL

--once --json must return the newest status, residual and contacts with every
field equal to what was published; the text view must show them; live --json
must print one object per interval; --once without a daemon must fail with
exit status 2. Needs an LCM network (a private net namespace, ttl=0)."""
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
from contactd import contact_t  # noqa: E402

monitor, url = sys.argv[1], sys.argv[2]
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


cfg = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
cfg.write(f"""model: {{urdf: rig.urdf}}
lcm:
  url: "{url}"
  channels:
    status: T_STATUS
    residual: T_RESIDUAL
    contacts: T_CONTACTS
""")
cfg.close()

published = {"status": {}, "residual": {}, "contacts": {}}
stop = threading.Event()


def contacts_at(tick):
    return fx.contacts(tick, [
        fx.contact("ee_ft", "panda_hand", [0.31, -0.02, 0.48], [0.0, 3.0, -4.0],
                   contact_t.FLAG_LOCALIZED | (contact_t.FLAG_NEW if tick % 3 == 0 else 0), onset=tick - 5),
        fx.contact("base_ft", "", [0.0, 0.0, 0.0], [12.5, 0.0, 0.0], contact_t.FLAG_NOT_PURE_FORCE, onset=7),
    ], suppressed=["ui_ft"])


def publisher():
    lc = lcm.LCM(url)
    tick = 100
    while not stop.is_set():
        s, r, c = fx.status(tick), fx.residual(tick), contacts_at(tick)
        published["status"][tick], published["residual"][tick], published["contacts"][tick] = s, r, c
        lc.publish("T_STATUS", s.encode())
        lc.publish("T_RESIDUAL", r.encode())
        lc.publish("T_CONTACTS", c.encode())
        tick += 1
        time.sleep(0.01)


th = threading.Thread(target=publisher, daemon=True)
th.start()
try:
    # --once --json, channels and URL from the configuration file
    p = subprocess.run([monitor, "--config", cfg.name, "--once", "--json", "--timeout", "10"],
                       capture_output=True, text=True, timeout=30)
    check(p.returncode == 0, f"--once --json exits 0 (got {p.returncode}, stderr {p.stderr.strip()!r})")
    lines = p.stdout.splitlines()
    check(len(lines) == 1, f"--once prints exactly one line (got {len(lines)})")
    js = json.loads(lines[0]) if lines else {}
    check(js.get("channels") == {"status": "T_STATUS", "residual": "T_RESIDUAL", "contacts": "T_CONTACTS"},
          f"channels taken from the configuration: {js.get('channels')}")
    check(js.get("url") == url, f"url taken from the configuration: {js.get('url')}")
    for kind in ("status", "residual", "contacts"):
        got = js.get(kind)
        if not isinstance(got, dict):
            check(False, f"{kind} present in the snapshot")
            continue
        msg = published[kind].get(got.get("tick"))
        check(msg is not None, f"{kind} tick {got.get('tick')} is one that was published")
        if msg is None:
            continue
        diffs = fx.compare(msg, got, kind)
        check(not diffs, f"{kind}: every field equals the published message" +
              ("" if not diffs else ": " + "; ".join(diffs[:5])))
        check(js["received"][kind] >= 1 and js["age_s"][kind] is not None and js["age_s"][kind] >= 0,
              f"{kind}: received count {js['received'][kind]}, age {js['age_s'][kind]}")
    got = js.get("contacts") or {}
    fl = [k.get("flag_names") for k in got.get("contacts", [])]
    want0 = ["localized", "new"] if got.get("tick", 1) % 3 == 0 else ["localized"]
    check(fl == [want0, ["not_pure_force"]], f"flag names {fl}")

    # text view
    p = subprocess.run([monitor, "--config", cfg.name, "--once", "--timeout", "10"],
                       capture_output=True, text=True, timeout=30)
    out = p.stdout
    check(p.returncode == 0, "--once (text) exits 0")
    for needle in ["0.00    3.00   -4.00", "state DEGRADED", "T_STATUS" if "no status" in out else "sensor ui_ft stale",
                   "joints_a", "bus-off", "base_ft", "ui_ft", "ee_ft", "STALE",
                   "contacts: 2 active", "panda_hand", "(not localized)", "not_pure_force",
                   "suppressed segments (stale sensor): ui_ft", "310.0", "5.00", "12.50"]:
        check(needle in out, f"text view shows '{needle}'")
    check("\033[" not in out, "no terminal control codes when stdout is not a terminal")

    # live mode, JSON lines
    p = subprocess.run([monitor, "--config", cfg.name, "--json", "--interval", "0.3", "--count", "3"],
                       capture_output=True, text=True, timeout=30)
    rows = [json.loads(x) for x in p.stdout.splitlines()]
    check(p.returncode == 0 and len(rows) == 3, f"live --json --count 3 prints 3 objects (got {len(rows)})")
    if len(rows) == 3:
        n = [r["received"]["residual"] for r in rows]
        check(n[0] > 0 and n[0] < n[1] < n[2], f"residual counts grow: {n}")
        rate = rows[2]["residual_rate_hz"]
        check(40 <= rate <= 150, f"residual rate about 100/s (got {rate:.1f})")
    # overrides beat the configuration
    p = subprocess.run([monitor, "--config", cfg.name, "--once", "--json", "--timeout", "1",
                        "--status-channel", "NOBODY_S", "--residual-channel", "NOBODY_R",
                        "--contacts-channel", "NOBODY_C"],
                       capture_output=True, text=True, timeout=30)
    js = json.loads(p.stdout.splitlines()[0]) if p.stdout.strip() else {}
    check(p.returncode == 2, f"--once without a daemon exits 2 (got {p.returncode})")
    check(js.get("status", 0) is None and js.get("residual", 0) is None and js.get("contacts", 0) is None,
          "and its snapshot says nothing was received")
    check("no status" in p.stderr and "no residuals" in p.stderr, f"and stderr says what is missing: {p.stderr.strip()!r}")
    # a daemon in FAULT publishes no residuals: its status alone is a complete snapshot
    def fault_status():
        for i in range(60):
            m = fx.status(5000 + i)
            m.state, m.state_name = 3, "FAULT"
            lc2.publish("F_STATUS", m.encode())
            time.sleep(0.01)

    lc2 = lcm.LCM(url)
    g = threading.Thread(target=fault_status)
    g.start()
    p = subprocess.run([monitor, "--config", cfg.name, "--once", "--json", "--timeout", "5",
                        "--status-channel", "F_STATUS", "--residual-channel", "F_NONE"],
                       capture_output=True, text=True, timeout=30)
    g.join()
    js = json.loads(p.stdout.splitlines()[0]) if p.stdout.strip() else {}
    check(p.returncode == 0 and (js.get("status") or {}).get("state_name") == "FAULT" and js.get("residual", 0) is None,
          f"FAULT without residuals: --once complete with the status alone (rc {p.returncode}, {p.stderr.strip()!r})")

    # a message of another type on a channel: counted, reported, not shown

    def garbage():
        for _ in range(100):
            lc2.publish("G_STATUS", b"\x01\x02not a status_t")
            time.sleep(0.01)

    g = threading.Thread(target=garbage)
    g.start()
    p = subprocess.run([monitor, "--config", cfg.name, "--once", "--json", "--timeout", "5",
                        "--status-channel", "G_STATUS"], capture_output=True, text=True, timeout=30)
    g.join()
    js = json.loads(p.stdout.splitlines()[0]) if p.stdout.strip() else {}
    check(p.returncode == 0 and js.get("status", 0) is None and js.get("received", {}).get("status", 0) >= 1
          and isinstance(js.get("residual"), dict),
          f"a foreign message on the status channel is received but not shown (rc {p.returncode})")
    check("did not decode" in p.stderr, f"and reported on stderr ({p.stderr.strip()!r})")
    # a bad configuration refuses with file:line:key
    bad = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
    bad.write("lcm:\n  channels:\n    status: [a, b]\n")
    bad.close()
    p = subprocess.run([monitor, "--config", bad.name, "--once"], capture_output=True, text=True, timeout=10)
    check(p.returncode == 1 and f"{bad.name}:3: key 'lcm.channels.status'" in p.stderr,
          f"bad configuration refused naming file:line:key ({p.stderr.strip()!r})")
    os.unlink(bad.name)
finally:
    stop.set()
    th.join()
    os.unlink(cfg.name)

print("monitor: %d failures" % len(failures))
sys.exit(1 if failures else 0)
