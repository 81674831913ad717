#!/usr/bin/env python3
"""contactd-export: a contactd LCM log as an MCAP file for Foxglove (and
Lichtblick), or as a Rerun recording.

  contactd-export LOG.lcm --mcap OUT.mcap [--config FILE] [--rate HZ]
  contactd-export LOG.lcm --rrd OUT.rrd [--config FILE] [--rate HZ]

The robot is the model as contactd loads it (`contactd-model info` of the
configuration, default $CONTACTD_CONFIG, else config/rig.yaml); the log's
messages are known by their type, whatever their channel. The MCAP's
topics, schemas and times are in docs/tools.md ("contactd-export"); a
Foxglove layout for it is written beside it (OUT.layout.json). Residual
topics are decimated to --rate Hz of log time (default 100; 0 keeps every
message); contacts keep the same grid while a contact is on, and every
change of the set of contacts; status and events are kept whole.
"""
import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "common"))
from contactd_tools import REPO  # noqa: E402
sys.path.insert(0, os.path.join(REPO, "wire"))     # wire/lcmlog.py: the LCM log reader
import lcmlog  # noqa: E402
from contactd_tools import model as cdmodel  # noqa: E402
import selection  # noqa: E402


def die(msg, code=1):
    print(f"contactd-export: {msg}", file=sys.stderr)
    sys.exit(code)


def main():
    t_start = time.perf_counter()
    ap = argparse.ArgumentParser(prog="contactd-export", description="a contactd LCM log as MCAP for Foxglove, "
                                 "or as a Rerun recording")
    ap.add_argument("log")
    ap.add_argument("--mcap", metavar="OUT.mcap")
    ap.add_argument("--rrd", metavar="OUT.rrd")
    ap.add_argument("--config", default=None)
    ap.add_argument("--rate", type=float, default=100.0, help="residual-derived topics, Hz (0: every message)")
    ap.add_argument("--no-meshes", action="store_true", help="MCAP: leave the visual meshes out (a smaller file)")
    a = ap.parse_args()
    if not (a.mcap or a.rrd):
        die("give --mcap OUT.mcap or --rrd OUT.rrd", 2)
    if a.rate < 0:
        die("--rate must be >= 0", 2)
    config = a.config or os.environ.get("CONTACTD_CONFIG") or os.path.join(REPO, "config", "rig.yaml")
    try:
        model = cdmodel.load(config)
    except cdmodel.ModelError as e:
        die(str(e))
    try:
        log = lcmlog.Log(a.log)
        sel = selection.Selection(log, model, a.rate)
    except lcmlog.LogError as e:
        die(str(e))
    if not sel.frames:
        die(f"{a.log}: no residual_t messages ({sel.counts['contacts']} contacts, {sel.counts['status']} status "
            "messages): nothing written")
    outs = []
    try:
        if a.mcap:
            import mcap_out
            outs.append(mcap_out.write(a.mcap, sel, model, meshes=not a.no_meshes))
        if a.rrd:
            import rrd_out
            outs.append(rrd_out.write(a.rrd, sel, model))
    except OSError as e:
        die(f"{e.filename or ''}: {e.strerror}")
    except rrd_missing() as e:
        die(str(e))
    log.close()
    c = sel.counts
    took = time.perf_counter() - t_start
    span = sel.span_s
    print(f"contactd-export: {os.path.basename(a.log)}: {c['residual']} residuals, {c['contacts']} contacts, "
          f"{c['status']} status, {c['events']} events over {span:.2f} s"
          f"{', %d undecodable' % c['bad'] if c['bad'] else ''}"
          f"{' (' + sel.problems + ')' if sel.problems else ''} -> {'; '.join(outs)} "
          f"in {took:.2f} s ({span / took:.0f}x real time)")
    if sel.problems:     # what the log lacked, in one line naming it
        print(f"contactd-export: {a.log}: {sel.problems}: the sound events exported", file=sys.stderr)
    return 0


def rrd_missing():
    try:
        import rrd_out
        return rrd_out.RerunMissing
    except ImportError:
        return ()


if __name__ == "__main__":
    sys.exit(main())
