#!/usr/bin/env python3
"""contactd-tune against simulated ground truth (run by test_tune).

    check_tune.py WORKDIR

1. The simulator writes 30 s of free motion (tests/scenarios/free_motion_long,
   its own seed) and the four 20 N steps of tests/scenarios/steps_20N as CAN
   logs, with the truth beside them.
2. contactd-tune proposes a configuration from the free-motion log (gain
   1500/s) and replays the steps with it.
3. Its predictions are checked against replays of the same logs through the
   daemon (contactd --replay, the product's code path) with the proposal
   merged into the rig's configuration:
   - false alarms at the proposed levels: predicted rate x duration < 0.05,
     measured: none;
   - false alarms at an aggressive force level, chosen so that the predicted
     share of 0.25 s blocks with an alarm is 30 % (the moment channel off): the
     measured share of 0.25 s blocks with a detection onset lies within three
     binomial standard deviations of it;
   - latency of every 20 N step: the daemon's detection onset within 2 ticks
     of the prediction, and so is the tool's own replay.
Prints one line per check; exit status 1 with the reason on the first failure.
"""
import json
import math
import os
import subprocess
import sys

import yaml

BIN = "build/bin"
RIG = "config/rig.yaml"


def run(cmd, **kw):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"check_tune: {' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-400:]}")
    return r.stdout + r.stderr


def merged_config(proposal, out, changes=None):
    """config/rig.yaml with the proposal's keys (and changes) merged in, paths absolute."""
    doc = yaml.safe_load(open(RIG))
    here = os.path.abspath(os.path.dirname(RIG))
    doc["model"]["urdf"] = os.path.join(here, doc["model"]["urdf"])
    doc["dbc"] = os.path.join(here, doc["dbc"])
    p = yaml.safe_load(open(proposal))
    doc["observer"].update(p["observer"])
    segs = doc["contact"].setdefault("segments", {})
    for s, v in p["contact"]["segments"].items():
        segs.setdefault(s, {}).update(v)
    doc["contact"]["joints"] = p["contact"]["joints"]
    for s, v in (changes or {}).items():
        segs[s].update(v)
    yaml.safe_dump(doc, open(out, "w"), sort_keys=False)
    return out


def onsets(jsonl, t0=1700000000.0, latency=80e-6, rate=8000.0):
    """Detection onsets per segment (sim ticks) from contactd --replay --output."""
    seen = {}
    for line in open(jsonl):
        d = json.loads(line)
        if d.get("type") != "contacts":
            continue
        for c in d["contacts"]:
            seen.setdefault((c["segment"], c["onset_tick"]), None)
    return sorted(seen)


def main():
    w = sys.argv[1]
    os.makedirs(w, exist_ok=True)
    free, steps = os.path.join(w, "free"), os.path.join(w, "steps")
    run([f"{BIN}/contactd-sim", "tests/scenarios/free_motion_long.yaml", "--duration", "30", "--seed", "611",
         "--out", free, "--no-samples"])
    run([f"{BIN}/contactd-sim", "tests/scenarios/steps_20N.yaml", "--out", steps, "--no-samples"])
    out = os.path.join(w, "tune")
    txt = run([f"{BIN}/contactd-tune", "--config", RIG, "--free", os.path.join(free, "can.log"), "--gains", "1500", "--block", "0.25",
               "--contacts", os.path.join(steps, "can.log"), "--truth", os.path.join(steps, "truth.jsonl"),
               "--out", out])
    print(txt.strip())
    tune = json.load(open(os.path.join(out, "tune.json")))
    g = tune["gains"][0]
    seconds, block = tune["seconds"], tune["block_s"]

    # 1. No false alarm at the proposal.
    cfg = merged_config(os.path.join(out, "proposal.yaml"), os.path.join(w, "tuned.yaml"))
    fo = os.path.join(w, "free_tuned.jsonl")
    run([f"{BIN}/contactd", "--config", cfg, "--replay", os.path.join(free, "can.log"), "--output", fo])
    expected = sum(v["predicted_per_hour"] for v in g["segments"].values()) * seconds / 3600
    found = onsets(fo)
    print(f"false alarms at the proposal: predicted {expected:.2e} in {seconds:.0f} s, measured {len(found)}")
    if expected > 0.05 or found:
        sys.exit(f"check_tune: false alarms at the proposal: predicted {expected:.3g}, measured {found}")

    # 2. An aggressive force level on the tool segment, predicted to fire in
    # 10 % of the blocks (in the fitted tail); the moment channel out of the way.
    seg = "ee_ft"
    mu, beta = g["segments"][seg]["gumbel_force"]
    p_target = 0.10
    level = mu - beta * math.log(-math.log1p(-p_target))
    # Release at once when the force drops below the level again (no
    # hysteresis, off_ticks 1), so that every block where the detector fires
    # from rest shows as a detection onset, as the prediction counts them.
    cfg2 = merged_config(os.path.join(out, "proposal.yaml"), os.path.join(w, "aggressive.yaml"),
                         {seg: {"force_on": float(level), "force_off": float(0.999 * level), "off_ticks": 1,
                                "moment_on": 1e4, "moment_off": 1e3}})
    # The detector's own alarms are what is predicted and counted: the
    # daemon's cross-check, which takes a tool alarm the base sensor does not
    # see for the tool sensor's fault (docs/safety.md), is off for them.
    doc = yaml.safe_load(open(cfg2))
    doc["health"]["cross_check"] = False
    yaml.safe_dump(doc, open(cfg2, "w"), sort_keys=False)
    fo2 = os.path.join(w, "free_aggressive.jsonl")
    run([f"{BIN}/contactd", "--config", cfg2, "--replay", os.path.join(free, "can.log"), "--output", fo2])
    rate = 8000.0
    start = None
    for line in open(fo2):
        d = json.loads(line)
        if d.get("type") == "residual" and d.get("state") == "RUNNING":
            start = d["tick"]
            break
    ticks = [t for s, t in onsets(fo2) if s == seg]
    # Blocks as the tool cut them: from 0.1 s after the start, 1 s each.
    first = (start or 0) + int(0.1 * rate)
    nblocks = tune["blocks"]
    hit = {int((t - first) // (block * rate)) for t in ticks if t >= first}
    hit = {b for b in hit if 0 <= b < nblocks}
    share = len(hit) / nblocks
    sd = math.sqrt(p_target * (1 - p_target) / nblocks)
    print(f"aggressive level {level:.3f} N on {seg}: predicted {100 * p_target:.0f} % of {nblocks} blocks with an alarm,"
          f" measured {100 * share:.1f} % (3 sigma {300 * sd:.1f} %)")
    if abs(share - p_target) > 3 * sd:
        sys.exit(f"check_tune: block alarm share {share:.3f}, predicted {p_target} (sd {sd:.3f})")

    # 3. Latency of the 20 N steps: the daemon's onsets against the prediction.
    so = os.path.join(w, "steps_tuned.jsonl")
    run([f"{BIN}/contactd", "--config", cfg, "--replay", os.path.join(steps, "can.log"), "--output", so])
    det = onsets(so)
    worst = 0
    for c in tune["contacts"]:
        mine = [t for s, t in det if s == c["segment"] and t >= c["onset_tick"]]
        measured = mine[0] - c["onset_tick"] if mine else None
        print(f"  {c['name']:12s} {c['segment']:8s} {c['force']:5.1f} N: predicted {c['predicted']} ticks, "
              f"contactd --replay {measured}, contactd-tune's replay {c['latency']}")
        if measured is None or c["predicted"] < 0:
            sys.exit(f"check_tune: {c['name']} not detected or not predicted")
        worst = max(worst, abs(measured - c["predicted"]), abs(c["latency"] - c["predicted"]))
    if worst > 2:
        sys.exit(f"check_tune: a latency differs from its prediction by {worst} ticks (more than 2)")
    print(f"latency predictions within {worst} ticks of both replays")


if __name__ == "__main__":
    main()
