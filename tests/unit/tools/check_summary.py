"""tools/demo/summary.py (the demo's contacts-against-truth table) on a
synthetic scenario whose answers are known by construction:

  truth: contact A on base_ft/panda_link3 from tick 100 to 600, |f| ramping
         0.2 N per tick from zero at tick 100 (first non-zero at 101, above
         the configured force_on 12.1 N from tick 161), point P, rows without
         segment wrenches (the force-only fallback); contact B on
         ee_ft/panda_hand, never detected; contact C on base_ft from tick 620,
         the same ramp and point, rows with the segment wrench: its moment
         about the base sensor's origin (0, 0, 0.04) m -- read off
         config/rig.urdf -- is 0.13189 m x |f|, above moment_on 1 N m from
         tick 658 (|f| > 7.582 N), before the force threshold (tick 681).
  log:   an episode on base_ft with onset 170 (delay 9 ticks from the
         threshold, 69 from the first non-zero force), points P + 2 mm along x on even ticks
         and P + 4 mm along y on odd ticks, link panda_link2 on 10 messages
         and panda_link3 on the rest; an episode on ui_ft no truth explains;
         an episode on base_ft with onset 670 at the true point (delay 12
         from the moment threshold, 49 from the start), link_mismatch
         flagged on one of its messages.
  The log's ticks run 5 behind the truth's, undone with --offset 5.

  check_summary.py PYTHON SUMMARY_SCRIPT"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
from contactd import contact_t  # noqa: E402

python, script = sys.argv[1:3]
failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)


tmp = tempfile.mkdtemp(prefix="cdt_summary_")
P = [0.1, -0.2, 0.45]
with open(os.path.join(tmp, "meta.json"), "w") as fh:
    json.dump({"joints": fx.JOINTS,
               "forces": [{"name": "A", "link": "panda_link3", "segment": "base_ft"},
                          {"name": "B", "link": "panda_hand", "segment": "ee_ft"},
                          {"name": "C", "link": "panda_link3", "segment": "base_ft"}]}, fh)
with open(os.path.join(tmp, "truth.jsonl"), "w") as fh:
    for k in range(1000):
        cs = []
        if 100 <= k <= 600:
            m = min(0.2 * (k - 100), 30.0)
            cs.append({"name": "A", "link": "panda_link3", "segment": "base_ft", "point_base": P,
                       "force_base": [0.0, -0.6 * m, 0.8 * m]})
        if 700 <= k <= 800:
            cs.append({"name": "B", "link": "panda_hand", "segment": "ee_ft", "point_base": [0.5, 0, 0.3],
                       "force_base": [0.0, 0.0, 20.0]})
        row = {"k": k, "t": k * 125e-6, "contacts": cs}
        if 620 <= k <= 900:
            m = 0.2 * (k - 620)
            f = [0.0, -0.6 * m, 0.8 * m]
            cs.append({"name": "C", "link": "panda_link3", "segment": "base_ft", "point_base": P, "force_base": f})
            mb = [P[1] * f[2] - P[2] * f[1], P[2] * f[0] - P[0] * f[2], P[0] * f[1] - P[1] * f[0]]
            row["q"] = [0.0] * 7
            row["segments"] = {"base_ft": f + mb, "ui_ft": [0.0] * 6, "ee_ft": [0.0] * 6}
        fh.write(json.dumps(row, separators=(",", ":")) + "\n")
# The model is the reference rig's (contactd-model info); the detection
# levels are those the daemon announces in its status messages.
cfg = os.path.join(fx.REPO, "config", "rig.yaml")

OFF = 5
log_path = os.path.join(tmp, "t.lcm")
log = lcm.EventLog(log_path, "w", overwrite=True)
st = fx.status(0)
st.force_on, st.moment_on = [12.1, 15.0, 15.0], [1.0, 3.0, 3.0]
log.write_event(st.utime, "CONTACTD_STATUS", st.encode())
n = 0
for k in range(170, 400):
    items = [fx.contact("base_ft", "panda_link2" if k < 180 else "panda_link3",
                        [P[0] + 0.002, P[1], P[2]] if k % 2 == 0 else [P[0], P[1] + 0.004, P[2]],
                        [0, -6, 8], contact_t.FLAG_LOCALIZED, onset=170 - OFF)]
    if 300 <= k < 320:
        items.append(fx.contact("ui_ft", "ui_handle", [0, 0, 1], [0, 0, -20], contact_t.FLAG_LOCALIZED,
                                onset=300 - OFF))
    m = fx.contacts(k - OFF, items)
    log.write_event(m.utime, "CONTACTD_CONTACTS", m.encode())
    n += 1
for k in range(670, 700):
    fl = contact_t.FLAG_LOCALIZED | (contact_t.FLAG_LINK_MISMATCH if k == 690 else 0)
    m = fx.contacts(k - OFF, [fx.contact("base_ft", "panda_link3", P, [0, -6, 8], fl, onset=670 - OFF)])
    log.write_event(m.utime, "CONTACTD_CONTACTS", m.encode())
    n += 1
log.close()

out = os.path.join(tmp, "s.json")
p = subprocess.run([python, script, log_path, tmp, "--config", cfg, "--offset", str(OFF), "--json", out],
                   capture_output=True, text=True, timeout=120)
print(p.stdout)
check(p.returncode == 0, f"summary exits 0 ({p.stderr.strip()[-200:]!r})")
s = json.load(open(out)) if os.path.exists(out) else {"contacts": [], "false_positives": []}
rows = {r["contact"]: r for r in s["contacts"]}
a, b, c = rows.get("A", {}), rows.get("B", {}), rows.get("C", {})
check(a.get("found") is True and a.get("segment") == "base_ft", "A found on base_ft")
check(a.get("link") == "panda_link3" and a.get("link_ok") is True, f"A: majority link panda_link3 ({a.get('link')})")
check(a.get("threshold_N") == 12.1 and a.get("threshold_Nm") == 1.0,
      f"A: thresholds from the daemon's status (got {a.get('threshold_N')}, {a.get('threshold_Nm')})")
check(a.get("onset_tick_sim") == 170, f"A: onset at truth tick 170 after the offset (got {a.get('onset_tick_sim')})")
check(a.get("k_threshold") == 161 and a.get("delay_ticks_from_threshold") == 9,
      f"A: force threshold at 161, detected 9 ticks later (got {a.get('k_threshold')}, {a.get('delay_ticks_from_threshold')})")
check(a.get("delay_ticks_from_start") == 69, f"A: 69 ticks after the first non-zero force (tick 101) (got {a.get('delay_ticks_from_start')})")
check(a.get("localized_messages") == 230, f"A: 230 localized messages (got {a.get('localized_messages')})")
# 115 samples at 2 mm and 115 at 4 mm: the median is the 115th smallest (2 mm), p90 and max 4 mm
check(abs(a.get("point_error_mm_median", 0) - 2.0) < 1e-9, f"A: median error 2 mm (got {a.get('point_error_mm_median')})")
check(abs(a.get("point_error_mm_p90", 0) - 4.0) < 1e-9, f"A: p90 error 4 mm (got {a.get('point_error_mm_p90')})")
check(abs(a.get("point_error_mm_max", 0) - 4.0) < 1e-9, f"A: max error 4 mm (got {a.get('point_error_mm_max')})")
check(a.get("flags") == [] and c.get("flags") == ["link_mismatch"],
      f"flags raised during an episode are listed (A {a.get('flags')}, C {c.get('flags')})")
check(b.get("found") is False and b.get("threshold_N") == 15.0, "B: not found; its threshold is ee_ft's 15 N")
check(c.get("found") is True and c.get("onset_tick_sim") == 670, f"C found at 670 (got {c.get('onset_tick_sim')})")
check(c.get("k_threshold") == 658 and c.get("delay_ticks_from_threshold") == 12,
      f"C: the moment trips first, at 658; 12 ticks delay (got {c.get('k_threshold')}, {c.get('delay_ticks_from_threshold')})")
check(c.get("delay_ticks_from_start") == 49 and c.get("point_error_mm_max") is not None and c["point_error_mm_max"] < 1e-9,
      f"C: 49 ticks from the start, point exact ({c.get('delay_ticks_from_start')}, {c.get('point_error_mm_max')})")
fp = s.get("false_positives", [])
check(len(fp) == 1 and fp[0]["segment"] == "ui_ft" and fp[0]["onset_tick_sim"] == 300,
      f"one false positive: ui_ft at tick 300 ({fp})")
check(s.get("contacts_messages") == n, f"{n} contacts messages read")
check("2 of 3 contacts found" in p.stdout and "NOT FOUND" in p.stdout, "the printed table says so")

print("summary: %d failures" % len(failures))
if not failures:
    subprocess.run(["rm", "-rf", tmp])
sys.exit(1 if failures else 0)
