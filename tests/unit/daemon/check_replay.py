#!/usr/bin/env python3
"""Offline replay of a simulated scenario against its ground truth, tick by tick.

  check_replay.py OUT.jsonl TRUTH.jsonl SENSOR

The log's tick k is the truth's tick k (offline mode ticks from the first frame
at the nominal period). References, computed here from the truth alone:
  - residuals: the true external wrench behind SENSOR and the true external joint
    torques, passed through the observer's first-order filter (gain K of the
    configuration, exact discrete step response exp(-K dt));
  - contacts: segment, link and point of the true contact; none before it.
Prints the measured errors and the detection delay; exits 1 on a violation.
"""
import json, math, sys

out, truth_path, sensor = sys.argv[1:4]
K_SENSOR = float(sys.argv[4]) if len(sys.argv) > 4 else 60.0
K_JOINT = float(sys.argv[5]) if len(sys.argv) > 5 else 50.0
DT = 1.0 / 8000
res, con = {}, {}
for line in open(out):
    o = json.loads(line)
    if o["type"] == "residual":
        res[o["tick"]] = o
    elif o["type"] == "contacts":
        con[o["tick"]] = o
truth = [json.loads(l) for l in open(truth_path)]
fails = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        fails.append(what)


a_s, a_j = 1 - math.exp(-K_SENSOR * DT), 1 - math.exp(-K_JOINT * DT)
ys, yj = [0.0] * 6, [0.0] * 7
err_f = err_m = err_j = 0.0
compared = 0
names = None
onset = None
for t in truth:
    k = t["k"]
    r = res.get(k)
    if r and r["state"] == "RUNNING":
        names = names or [s["name"] for s in r["sensors"]]
        rs = r["sensors"][names.index(sensor)]["r"]
        err_f = max(err_f, max(abs(rs[i] - ys[i]) for i in range(3)))
        err_m = max(err_m, max(abs(rs[i] - ys[i]) for i in range(3, 6)))
        err_j = max(err_j, max(abs(r["joints"]["r"][i] - yj[i]) for i in range(7)))
        compared += 1
    x = t["sensors"][sensor]["ext"]
    ys = [ys[i] + a_s * (x[i] - ys[i]) for i in range(6)]
    yj = [yj[i] + a_j * (t["tau_ext"][i] - yj[i]) for i in range(7)]
    if onset is None and t["contacts"]:
        onset = k
check(compared > 0.9 * len(truth), "residuals compared on %d of %d ticks" % (compared, len(truth)))
check(err_f < 0.2, "%s force residual vs filtered truth: max error %.4f N" % (sensor, err_f))
check(err_m < 0.05, "%s moment residual vs filtered truth: max error %.4f N m" % (sensor, err_m))
check(err_j < 0.4, "joint residuals vs filtered true tau_ext: max error %.4f N m" % err_j)

check(onset is not None, "the scenario has a contact (truth onset at tick %s)" % onset)
early = [k for k, c in con.items() if c["contacts"] and k < onset]
check(not early, "no contact reported before the true onset (%d ticks)" % len(early))
tc = truth[onset]["contacts"][0]
first = min((k for k, c in con.items() if c["contacts"]), default=None)
check(first is not None, "a contact is reported")
if first is not None:
    delay_ms = (first - onset) * DT * 1e3
    check(0 <= delay_ms < 40, "detection delay %.2f ms (%d ticks)" % (delay_ms, first - onset))
    # From 50 ms after detection (the residual has risen) to the release.
    worst, n, missed = 0.0, 0, 0
    for t in truth[first + 400:]:
        if not t["contacts"]:
            break
        want = t["contacts"][0]
        c = con.get(t["k"], {"contacts": []})
        got = [x for x in c["contacts"] if x["segment"] == want["segment"]]
        if got and "localized" in got[0]["flags"] and got[0]["link"] == want["link"]:
            worst = max(worst, math.dist(got[0]["point_base"], want["point_base"]))
            n += 1
        else:
            missed += 1
    check(missed == 0, "contact on %s / %s localized at every tick of the steady contact (%d missed)" %
          (tc["segment"], tc["link"], missed))
    check(n > 1000, "contact compared on %d ticks of the steady contact" % n)
    check(worst < 0.005, "contact point error: max %.2f mm" % (worst * 1e3))
if fails:
    print("%d check(s) failed" % len(fails))
    sys.exit(1)
