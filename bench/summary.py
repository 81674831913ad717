#!/usr/bin/env python3
"""One screen of the figures `make bench` measured, against their goals.

    bench/summary.py DIR            print the summary of DIR/*.json
    bench/summary.py DIR --stamp    first add the machine (CPU, cores, kernel,
                                    time) to every JSON in DIR that lacks it

Each figure is read from the benchmark's own JSON; one that is missing is
printed as "not measured", never as a number.
"""
import json
import os
import platform
import sys
import time


def machine():
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "kernel": platform.release(),
            "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def stamp(d):
    m = machine()
    for name in sorted(os.listdir(d)):
        p = os.path.join(d, name)
        if not name.endswith(".json") or not os.path.isfile(p):
            continue
        try:
            data = json.load(open(p))
        except (OSError, ValueError):
            continue
        if isinstance(data, dict) and "machine" not in data:
            data["machine"] = m
            with open(p, "w") as f:
                json.dump(data, f, indent=1)
                f.write("\n")


def get(d, file, *path):
    try:
        v = json.load(open(os.path.join(d, file)))
        for k in path:
            v = v[k]
        return v
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        return None


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: bench/summary.py DIR [--stamp]")
    d = sys.argv[1]
    if "--stamp" in sys.argv[2:]:
        stamp(d)
    rate = get(d, "daemon.json", "live", "rate_hz") or 8000.0
    ext = get(d, "bench_pinocchio.json", "contactd_extended_step", "median")
    step = get(d, "bench_core.json", "cd_step", "median")
    tick = get(d, "daemon.json", "tick_offline", "p50_us")
    rows = [
        # (figure, value, unit, goal text, ok(value) or None)
        ("extended step / Pinocchio dense", get(d, "bench_pinocchio.json", "ratio_extended_pinocchio_dense"),
         "", "<= 0.15", lambda v: v <= 0.15),
        ("extended step / Pinocchio RNEA", get(d, "bench_pinocchio.json", "ratio_extended_pinocchio_rnea"),
         "", "<= 0.5", lambda v: v <= 0.5),
        ("extended observer step", ext, "ns", "", None),
        ("cd_step (no contact)", step, "ns", "", None),
        ("tick body offline p50 / its own cd_step", get(d, "daemon.json", "tick_offline", "body_over_own_step"),
         "", "<= 2", lambda v: v <= 2),
        ("  its own cd_step p50 (rig traffic)", (get(d, "daemon.json", "tick_offline", "own_step_p50_us") or 0) * 1e3
         or None, "ns", "", None),
        ("  tick body beyond its step p50", get(d, "daemon.json", "tick_offline", "beyond_step_p50_us"), "us", "",
         None),
        ("tick body offline p50 / bench_core cd_step", (tick * 1e3 / step) if tick and step else None, "", "", None),
        ("offline replay, default outputs", (get(d, "daemon.json", "replay", "ticks_per_s_default_outputs") or 0)
         / rate or None, "x real time", ">= 100, aim 300", lambda v: v >= 100),
        ("offline replay, every stream full rate", (get(d, "daemon.json", "replay", "ticks_per_s_with_outputs") or 0)
         / rate or None, "x real time", "", None),
        ("offline replay, loop only", (get(d, "daemon.json", "replay", "ticks_per_s_loop_only") or 0) / rate
         or None, "x real time", ">= 300", lambda v: v >= 300),
        ("live loop wake-up p99 (host)", get(d, "daemon.json", "live", "wake_p99_us"), "us", "", None),
        ("live loop overruns (host)", get(d, "daemon.json", "live", "overruns"), "", "", None),
        ("work per tick p50 (host)", get(d, "daemon.json", "live", "work_p50_us"), "us", "", None),
        ("DBC decode", get(d, "drivers.json", "decode_ns_per_frame", "median"), "ns/frame", "", None),
        ("3 contacts, whole cd_step", get(d, "bench_localize.json", "cd_step_3_contacts_ns", "median"), "ns", "",
         None),
        ("end-to-end frame -> subscriber p50 (host)", get(d, "daemon_e2e_host.json", "e2e_p50_us"), "us", "", None),
        ("bed boot", get(d, "bed.json", "boot_s"), "s", "", None),
        ("bed 8 kHz loop wake-up p99", get(d, "bed.json", "live_loop_in_bed", "wake_p99_us"), "us", "", None),
        ("replayer pacing late p99 (dry run)", get(d, "replay_pacing.json", "late_p99_us"), "us", "", None),
        ("contactd-export --mcap, 30 s log", get(d, "export.json", "mcap", "x_real_time"), "x real time", ">= 50",
         lambda v: v >= 50),
        ("  its CPU time", get(d, "export.json", "mcap", "cpu_s"), "s", "", None),
        ("contactd-view --live: residuals taken", get(d, "view_live.json", "view", "share", "residual"), "", "", None),
        ("contactd-view --live: contacts, status taken", get(d, "view_live.json", "view", "share_min_contacts_status"),
         "", ">= 0.99", lambda v: v >= 0.99),
    ]
    m = machine()
    print(f"bench summary ({m['cpu']}, {m['cores']} cores), from {d}/")
    for name, v, unit, goal, ok in rows:
        if v is None:
            val, mark = "not measured", ""
        else:
            num = f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"
            val = f"{num} {unit}".strip()
            mark = "" if ok is None else ("  ok" if ok(v) else "  MISSED")
        g = f"  (goal {goal})" if goal else ""
        print(f"  {name:<42} {val:>18}{g}{mark}")


if __name__ == "__main__":
    main()
