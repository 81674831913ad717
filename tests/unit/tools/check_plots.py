"""tools/plots/contactd_plots.py on a synthetic LCM log written here with the
lcm package's EventLog: the PNGs must be written and be real images, and the
summary must account for exactly what the log holds.

  check_plots.py PYTHON PLOTS_SCRIPT"""
import json
import os
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
from contactd import contact_t  # noqa: E402

python, script = sys.argv[1:3]
REPO = fx.REPO
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


tmp = tempfile.mkdtemp(prefix="cdt_plots_")
log_path = os.path.join(tmp, "t.lcm")
log = lcm.EventLog(log_path, "w", overwrite=True)
N = 1000                       # 1 s of residuals at 1 kHz, tick = 8 * index (8 kHz loop, decimated)
PA = [0.35, 0.05, 0.62]
FA = [0.0, 0.0, -25.0]
ncon = 0
for i in range(N):
    tick = 8 * i
    r = fx.residual(tick)
    r.utime = 5_000_000 + i * 1000
    r.q = [0.1 * j + 0.2 * i / N for j in range(7)]
    log.write_event(r.utime, "CONTACTD_RESIDUAL", r.encode())
    if i % 100 == 0:
        s = fx.status(tick)
        s.utime = r.utime
        log.write_event(s.utime, "CONTACTD_STATUS", s.encode())
    items = []
    if 300 <= i < 600:         # ee_ft contact, localized, 25 N
        items.append(fx.contact("ee_ft", "panda_hand", PA, FA, contact_t.FLAG_LOCALIZED, onset=8 * 300))
    if 500 <= i < 800:         # base_ft contact, not localized, force ramps to 40 N
        f = 40.0 * (i - 499) / 300
        items.append(fx.contact("base_ft", "", [0, 0, 0], [f, 0, 0], contact_t.FLAG_NOT_PURE_FORCE, onset=8 * 500))
    if items or i in (600, 800):   # every tick while active, and the release message
        m = fx.contacts(tick, items)
        m.utime = r.utime
        log.write_event(m.utime, "CONTACTD_CONTACTS", m.encode())
        ncon += 1
log.close()

out = os.path.join(tmp, "plots")
p = subprocess.run([python, script, log_path, "--out", out, "--config", os.path.join(REPO, "config", "rig.yaml")],
                   capture_output=True, text=True, timeout=300)
check(p.returncode == 0, f"plots exits 0 ({p.stderr.strip()[-300:]!r})")
for name in ("residuals.png", "wrenches.png", "contacts_time.png", "contacts_robot.png"):
    path = os.path.join(out, name)
    ok = os.path.exists(path)
    w = h = 0
    if ok:
        with open(path, "rb") as fh:
            head = fh.read(24)
        ok = head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
        if ok:
            w, h = struct.unpack(">II", head[16:24])
    check(ok and w >= 400 and h >= 400 and os.path.getsize(path) > 20000,
          f"{name}: a PNG image {w}x{h}, {os.path.getsize(path) if os.path.exists(path) else 0} bytes")

try:
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
except (OSError, ValueError) as e:
    s = {}
    check(False, f"summary.json readable ({e})")
if s:
    check(s["residual"]["count"] == N, f"summary: {N} residuals (got {s['residual']['count']})")
    check(s["residual"]["first_tick"] == 0 and s["residual"]["last_tick"] == 8 * (N - 1), "summary: tick range")
    check(abs(s["residual"]["duration_s"] - (N - 1) * 1e-3) < 1e-9, f"summary: duration {s['residual']['duration_s']}")
    check(s["residual"]["sensors"] == fx.SENSORS, "summary: sensor names")
    check(s["status"]["count"] == N // 100, f"summary: {N // 100} status (got {s['status']['count']})")
    check(s["contacts"]["messages"] == ncon, f"summary: {ncon} contacts messages (got {s['contacts']['messages']})")
    eps = s["contacts"]["episodes"]
    check(len(eps) == 2, f"summary: 2 contact episodes (got {len(eps)})")
    if len(eps) == 2:
        a, b = eps
        check(a["segment"] == "ee_ft" and a["link"] == "panda_hand" and a["onset_tick"] == 2400,
              f"episode 1: ee_ft on panda_hand from tick 2400 ({a['segment']}, {a['link']}, {a['onset_tick']})")
        check(abs(a["start_s"] - 0.300) < 1e-9 and abs(a["end_s"] - 0.599) < 1e-9,
              f"episode 1: 0.300..0.599 s (got {a['start_s']}..{a['end_s']})")
        check(a["localized_messages"] == 300 and a["mean_point_base"] is not None and
              max(abs(x - y) for x, y in zip(a["mean_point_base"], PA)) < 1e-12,
              f"episode 1: 300 localized, point {a['mean_point_base']}")
        check(abs(a["max_force"] - 25.0) < 1e-9, f"episode 1: max force 25 N (got {a['max_force']})")
        check(b["segment"] == "base_ft" and b["localized_messages"] == 0 and b["mean_point_base"] is None,
              "episode 2: base_ft, never localized")
        check(abs(b["max_force"] - 40.0 * 300 / 300) < 1e-9 and abs(b["start_s"] - 0.5) < 1e-9 and
              abs(b["end_s"] - 0.799) < 1e-9, f"episode 2: up to 40 N, 0.5..0.799 s (got {b['max_force']})")

# with the simulator's truth beside it (truth.jsonl rows as contactd-sim writes them)
truth = os.path.join(tmp, "truth.jsonl")
with open(truth, "w") as fh:
    for i in range(0, N * 8, 8):
        row = {"k": i, "t": i * 125e-6, "contacts": [],
               "sensors": {s_: {"ext": [0.0] * 6, "ext_base": [0.0, 0.0, -25.0 if 2400 <= i < 4800 else 0.0, 0, 0, 0]}
                           for s_ in fx.SENSORS}}
        if 2400 <= i < 4800:
            row["contacts"].append({"name": "A", "link": "panda_hand", "segment": "ee_ft", "point_base": PA,
                                    "force_base": FA})
        fh.write(json.dumps(row) + "\n")
out2 = os.path.join(tmp, "plots-truth")
p = subprocess.run([python, script, log_path, "--out", out2, "--truth", truth], capture_output=True, text=True,
                   timeout=300)
check(p.returncode == 0 and all(os.path.getsize(os.path.join(out2, n)) > 20000 for n in
                                ("residuals.png", "contacts_time.png", "contacts_robot.png")),
      f"with --truth: plots written ({p.stderr.strip()[-200:]!r})")

# a log without residuals is refused, naming the channel
empty = os.path.join(tmp, "empty.lcm")
log = lcm.EventLog(empty, "w", overwrite=True)
log.write_event(1, "OTHER", b"x")
log.close()
p = subprocess.run([python, script, empty, "--out", os.path.join(tmp, "e")], capture_output=True, text=True, timeout=120)
check(p.returncode != 0 and "no residual_t messages" in p.stderr and len(p.stderr.strip().splitlines()) == 1,
      f"a log without residuals is refused ({p.stderr.strip()[-120:]!r})")

print("plots: %d failures" % len(failures))
if not failures:
    subprocess.run(["rm", "-rf", tmp])
else:
    print("plots: left", tmp)
sys.exit(1 if failures else 0)
