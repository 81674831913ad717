#!/usr/bin/env python3
"""contactd example supervisor in Python: subscribes to contactd's contacts and
decides a reaction -- STOP, RETRACT, COMPLY or NONE -- per message.

The policy (an example, not a safety function; the C example implements the
same one, see docs/supervisor.md):

  per contact, by segment and force magnitude |f|:
      |f| <  comply_below            -> COMPLY
      comply_below <= |f| < stop_at  -> RETRACT  (along f/|f|, base frame)
      |f| >= stop_at                 -> STOP
  reference rig: base_ft 0/60 N, ui_ft 150/150 N, ee_ft 20/80 N;
  a segment without a rule -> STOP
  whole message: FAULT state -> STOP, a suppressed segment -> STOP,
  no contact -> NONE; the most severe decision wins.

  supervisor.py [--config FILE] [--url URL] [--channel C] [--rule SEG=C,S]...
                [--json] [--every] [--count N]
"""
import argparse
import json
import math
import os
import signal
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))

import lcm  # noqa: E402
from contactd import contacts_t, status_t  # noqa: E402

NONE, COMPLY, RETRACT, STOP = 0, 1, 2, 3
NAMES = {NONE: "NONE", COMPLY: "COMPLY", RETRACT: "RETRACT", STOP: "STOP"}
DEFAULT_RULES = {"base_ft": (0.0, 60.0), "ui_ft": (150.0, 150.0), "ee_ft": (20.0, 80.0)}


def parse_rule(spec):
    """'SEG=COMPLY_BELOW,STOP_AT' -> (seg, (comply_below, stop_at))."""
    seg, eq, rest = spec.partition("=")
    parts = rest.split(",")
    if not seg or not eq or len(parts) != 2:
        raise ValueError(f"rule '{spec}': expected SEGMENT=COMPLY_BELOW,STOP_AT (newtons)")
    c, s = float(parts[0]), float(parts[1])
    if not (0 <= c <= s) or not math.isfinite(s):
        raise ValueError(f"rule '{spec}': expected 0 <= COMPLY_BELOW <= STOP_AT, got {c} and {s}")
    return seg, (c, s)


def decide(rules, msg):
    """Returns (action, contact index or -1, |f|, retract direction, reason)."""
    best = (NONE, -1, 0.0, [0.0, 0.0, 0.0], "no contact")
    for i, k in enumerate(msg.contacts):
        f = list(k.force_base)
        mag = math.sqrt(sum(x * x for x in f))
        rule = rules.get(k.segment)
        if rule is None:
            act, why = STOP, f"no rule for segment {k.segment}"
        elif mag >= rule[1]:
            act, why = STOP, f"{mag:.1f} N >= stop limit {rule[1]:.1f} N on {k.segment}"
        elif mag >= rule[0]:
            act, why = RETRACT, f"{mag:.1f} N in [{rule[0]:.1f}, {rule[1]:.1f}) N on {k.segment}"
        else:
            act, why = COMPLY, f"{mag:.1f} N < comply limit {rule[0]:.1f} N on {k.segment}"
        if act > best[0]:
            d = [x / mag for x in f] if act == RETRACT and mag > 0 else [0.0, 0.0, 0.0]
            best = (act, i, mag, d, why)
    if msg.nsuppressed > 0 and best[0] < STOP:
        best = (STOP, -1, 0.0, [0.0, 0.0, 0.0], f"segment {msg.suppressed[0]} suppressed (stale sensor)")
    if msg.state == status_t.STATE_FAULT and best[0] < STOP:
        best = (STOP, -1, 0.0, [0.0, 0.0, 0.0], "daemon in FAULT (observer held)")
    return best


def lcm_section(path):
    """URL and contacts channel from a contactd configuration's `lcm:` section."""
    import yaml
    with open(path) as fh:
        doc = yaml.safe_load(fh) or {}
    sec = doc.get("lcm") or {}
    chans = sec.get("channels") or {}
    return sec.get("url", ""), chans.get("contacts") or sec.get("contacts_channel") or "CONTACTD_CONTACTS"


def main():
    ap = argparse.ArgumentParser(description="contactd example supervisor (Python)")
    ap.add_argument("--config")
    ap.add_argument("--url")
    ap.add_argument("--channel")
    ap.add_argument("--rule", action="append", default=[])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--every", action="store_true")
    ap.add_argument("--count", type=int, default=0)
    a = ap.parse_args()

    url, channel = "", "CONTACTD_CONTACTS"
    named = a.config or os.environ.get("CONTACTD_CONFIG")
    config = named or os.path.join(REPO, "config", "rig.yaml")
    if named and not os.path.exists(named):
        sys.exit(f"supervisor.py: {named}: no such configuration file")
    if os.path.exists(config):
        url, channel = lcm_section(config)
    url = a.url or url
    channel = a.channel or channel
    rules = dict(DEFAULT_RULES)
    try:
        for r in a.rule:
            seg, lim = parse_rule(r)
            rules[seg] = lim
    except ValueError as e:
        sys.exit(f"supervisor.py: --rule: {e}")

    lc = lcm.LCM(url) if url else lcm.LCM()
    state = {"seen": 0, "last": None}

    def on_contacts(ch, data):
        try:
            msg = contacts_t.decode(data)
        except ValueError as e:   # another type on the channel: say so, keep going
            print(f"supervisor.py: {ch}: not a contacts_t message ({e})", file=sys.stderr, flush=True)
            return
        act, idx, mag, d, why = decide(rules, msg)
        state["seen"] += 1
        if not a.every and act == state["last"]:
            return
        state["last"] = act
        k = msg.contacts[idx] if idx >= 0 else None
        if a.json:
            print(json.dumps({"tick": msg.tick, "decision": NAMES[act], "segment": k.segment if k else "",
                              "link": k.link if k else "", "force": mag, "direction": d, "reason": why}),
                  flush=True)
        else:
            line = f"tick {msg.tick} {NAMES[act]:<7}"
            if k:
                line += f" segment {k.segment} link {k.link or '-'} |f| {mag:.1f} N"
            if act == RETRACT:
                line += " retract along [%.2f %.2f %.2f]" % tuple(d)
            print(f"{line}  ({why})", flush=True)

    lc.subscribe(channel, on_contacts)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    print(f"ready: supervisor.py on {channel}", file=sys.stderr, flush=True)
    try:
        while not a.count or state["seen"] < a.count:
            lc.handle_timeout(200)
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
