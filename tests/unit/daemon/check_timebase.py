#!/usr/bin/env python3
"""Residuals of a log against the same log replayed slower (stamps stretched).

  check_timebase.py stretch LOG SLOW.log FACTOR
  check_timebase.py ORIG.jsonl SLOW.jsonl FACTOR {same|differ}

stretch writes the candump LOG with every frame's time from the first one
multiplied by FACTOR (a sender that fell behind, frames arriving FACTOR
times further apart than they were sampled; their counters unchanged).

SLOW's frames are FACTOR periods apart where ORIG's are one, so ORIG's tick k
and SLOW's tick FACTOR*k are the ticks at which the same joint sample
arrives. The two runs start the observer on different samples (the health
machine leaves INIT after a number of ticks, not of samples), and the sensor
jump matrix is refreshed every few steps from the q of that step, so the
runs agree exactly only once the start has decayed (K = 50/s: e^-50 after
1 s) and up to that refresh's phase: the comparison begins at the second
second and allows 1e-5.

  same:   every residual within 1e-5 (N, N m): the steps were timed by the
          senders' counters, not by the stamps;
  differ: the largest difference is above 0.1: a timebase that believes the
          stamps sees a slower robot than the one that moved, and its
          momentum balance no longer holds (the negative control)."""
import json, sys

START = 8000   # ticks of ORIG (1 s at 8 kHz)


def stretch(src, dst, f):
    t0 = None
    with open(src) as i, open(dst, "w") as o:
        for n, line in enumerate(i, 1):
            if not line.startswith("("):
                sys.exit("check_timebase: %s:%d: expected a candump line '(seconds) iface frame'" % (src, n))
            end = line.index(")")
            us = round(float(line[1:end]) * 1e6)
            t0 = us if t0 is None else t0
            t = t0 + (us - t0) * f
            o.write("(%d.%06d%s" % (t // 1000000, t % 1000000, line[end:]))


if sys.argv[1] == "stretch":
    stretch(sys.argv[2], sys.argv[3], int(sys.argv[4]))
    sys.exit(0)
orig, slow, f, want = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]


def residuals(path):
    out = {}
    for line in open(path):
        o = json.loads(line)
        if o["type"] == "residual":
            out[o["tick"]] = o["joints"]["r"] + [x for s in o["sensors"] for x in s["r"]]
    return out


a, b = residuals(orig), residuals(slow)
ticks = [k for k in sorted(a) if k >= START]
pairs = [(k, a[k], b[f * k]) for k in ticks if f * k in b]
if not pairs or len(pairs) < 0.99 * len(ticks):
    sys.exit("check_timebase: %s: only %d of %d ticks have a counterpart at %d*k in %s" %
             (orig, len(pairs), len(ticks), f, slow))
worst, at = 0.0, None
for k, x, y in pairs:
    d = max(abs(u - v) for u, v in zip(x, y))
    if d > worst:
        worst, at = d, k
peak = max(abs(u) for _, x, _ in pairs for u in x)
ok = worst <= 1e-5 if want == "same" else worst > 0.1
print("%s: %d ticks compared (residuals up to %.3g): largest difference %.3g at tick %s (%s expected): %s" %
      (slow, len(pairs), peak, worst, at, "<= 1e-5" if want == "same" else "> 0.1", "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
