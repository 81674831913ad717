#!/usr/bin/env python3
"""The end of `make paper`: per rig at its default configuration, the figures
the detection work is judged by, from the JSON the earlier steps wrote.

    summary.py PAPER_DIR RIG.yaml [RIG.yaml ...]

  - detection latency of 20 N steps per site and segment (paper_detect steps),
    and the 5-100 N curve;
  - false detections over the free-motion run (paper_detect free) and the
    margin: the largest detector input seen, as a share of the detection level;
  - localization: median / p95 point error per scenario contact, from the
    identification estimate once settled (contacts.py);
  - the joint check: false flags on right localizations, hits on wrong links;
  - the decoupling error at the end-effector (paper_fig4).
A rig measured through contactd's own loop (rig_cots: its devices at their
rates) has no in-process localization table; its end-to-end run (the
simulator's CAN traffic replayed by contactd) is printed instead, and the
rigs' latencies and false detections end the summary side by side.
Exit status 1 if a file is missing.
"""
import json
import os
import sys


def load(path):
    if not os.path.exists(path):
        sys.exit(f"summary.py: {path} is missing (an earlier step of make paper did not run)")
    return json.load(open(path))


def main():
    d = sys.argv[1]
    side = []
    for rig in sys.argv[2:]:
        n = os.path.splitext(os.path.basename(rig))[0]
        lat = load(os.path.join(d, f"latency_{n}.json"))
        free = load(os.path.join(d, f"free_{n}.json"))
        daemon = lat.get("through_daemon", False)
        con = None if daemon else load(os.path.join(d, "contacts.json" if n == "rig" else f"contacts_{n}.json"))
        f4 = load(os.path.join(d, "fig4.json" if n == "rig" else os.path.join(n, "fig4.json")))
        print(f"\n==== {rig} (default configuration" + (", through contactd's loop on its devices' traffic)" if daemon else ")"))
        sizes = lat["sizes"]
        i20 = sizes.index(20) if 20 in sizes else None
        print("  detection latency, ticks of 125 us from the first tick of a step (goal <= 16, aim <= 8 at 20 N):")
        print("    %-10s %-8s %-12s" % ("site", "segment", "link") + "".join(f" {s:>5g}N" for s in sizes) +
              "   joints at 20 N")
        worst = 0
        for s in lat["sites"]:
            row = "".join(f" {v:>6d}" if v >= 0 else "   miss" for v in s["latency_ticks"])
            j = s["joint_latency_ticks"][i20] if i20 is not None else -1
            print("    %-10s %-8s %-12s%s   %s" % (s["name"], s["segment"], s["link"], row,
                                                  j if j >= 0 else "below level"))
            if i20 is not None:
                v = s["latency_ticks"][i20]
                worst = max(worst, v if v >= 0 else 10 ** 9)
            if s["other_segments"]:
                print(f"      detected on other segments during the steps: {s['other_segments']}")
        if i20 is not None:
            print(f"    slowest 20 N detection: {worst} ticks ({worst * 0.125:.3f} ms)")
        l20 = [s["latency_ticks"][i20] for s in lat["sites"] if i20 is not None and s["latency_ticks"][i20] >= 0]
        side.append((n, sorted(l20)[len(l20) // 2] * 0.125 if l20 else None, worst * 0.125 if l20 else None,
                     free["false_detections"], free["minutes"], f4["extended"]["ee_force_max"]))
        print(f"  free motion: {free['false_detections']} false detections in {free['minutes']:.1f} min; "
              "margin (largest detector input / level, CUSUM g / h):")
        for seg, v in free["segments"].items():
            g = v["max_cusum_over_h"]
            print(f"    {seg:8s} {v['max_level']:.3f}   g/h {g:.3f}" if g >= 0 else f"    {seg:8s} {v['max_level']:.3f}")
        if con is None:
            e2e = os.path.join(d, f"demo_{n}.json")
            if os.path.exists(e2e):
                j = json.load(open(e2e))
                print("  end to end (the multi-contact scenario's CAN traffic replayed by contactd):")
                for r in j.get("contacts", []):
                    print(f"    {r['contact']:11s} {r['segment']:8s} " + (
                        f"found on {r['link']} ({'right' if r['link_ok'] else 'WRONG'} link), point error "
                        f"{r['point_error_mm_median']:.1f} mm, {r['delay_ms_from_threshold']:.1f} ms after its threshold"
                        if r.get("found") and r.get("point_error_mm_median") is not None and
                        r.get("delay_ms_from_threshold") is not None else
                        ("found on " + r["link"] if r.get("found") else "not found (its segment carries another contact)")))
                print(f"    false positives: {len(j.get('false_positives', []))}")
            e = f4["extended"]
            print(f"  decoupling (Fig. 4) through its devices at {f4.get('rate_hz', 0):g} Hz: end-effector force "
                  f"error max {e['ee_force_max']:.2e} N (rms {e['ee_force_rms']:.2e}), base force max "
                  f"{e['base_force_max']:.2e} N (rms {e['base_force_rms']:.2e})")
            continue
        print("  localization, settled identification estimate, point error mm median / p95 (settling samples: median):")
        for sc, r in con.items():
            if sc.startswith("_"):
                continue
            for seg, o in r["segments"].items():
                for nm, b in (o.get("by_contact") or {}).items():
                    st = o.get("settling_point_error_mm_median")
                    print(f"    {sc:20s} {nm:18s} {seg:8s} {b['point_error_mm_median']:7.1f} / {b['point_error_mm_p95']:7.1f}"
                          + (f"   (settling {st:.1f})" if st is not None else "") +
                          ("" if b["right_link_share"] is None else f"   link {100 * b['right_link_share']:.0f} % right"))
                if o["missed"]:
                    print(f"    {sc:20s} {seg:8s} {o['missed']} contact(s) missed")
        t = con["_joint_check"]
        print(f"  joint check: false flags on right localizations {t['false_flags']} of {t['right_samples']} samples "
              f"({100.0 * t['false_flags'] / max(1, t['right_samples']):.2f} %); hits on wrong links {t['hits']} of "
              f"{t['trials']} ({100.0 * t['hits'] / max(1, t['trials']):.1f} %); same-joint links (cannot be told) "
              f"{t['same_hits']} of {t['same_trials']}")
        e = f4["extended"]
        print(f"  decoupling (Fig. 4), extended observer: end-effector force error max {e['ee_force_max']:.2e} N, "
              f"base force max {e['base_force_max']:.2e} N")
    if len(side) > 1:
        print("\n==== side by side")
        print("  %-10s %16s %16s %22s %16s" % ("rig", "20 N median ms", "20 N slowest ms", "false detections", "decoupling N"))
        for n, med, worst, fd, mins, dec in side:
            print("  %-10s %16s %16s %14d in %4.1f min %16.2e" % (
                n, "-" if med is None else "%.3f" % med, "-" if worst is None else "%.3f" % worst, fd, mins, dec))


if __name__ == "__main__":
    main()
