#!/usr/bin/env python3
"""Multi-contact figure: simultaneous contacts on the structure, the handle and
the tool (tests/scenarios/multi_contact.yaml) as contactd found them in its
offline mode, against the simulator's ground truth.

    multi_contact.py SCENARIO_DIR DAEMON_OUT.jsonl DAEMON.lcm OUTDIR [CORE.csv]

Top: each segment's external force |f| from contactd's residuals (segment
wrench = its sensor's residual minus those of the sensors directly below,
base frame) and the true one. Middle and bottom: the contact points contactd
published (contacts_t, base frame) and the true points, and the point error
in mm. When the daemon's LCM log holds no contacts, the points come from
CORE.csv (paper_multi: the same scenario through the core step in process,
with the scenario's noise and model errors but without the CAN encoding),
and the figure says so. Writes OUTDIR/multi_contact.png and
OUTDIR/multi_contact.json.
"""
import json
import math
import os
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))
sys.path.insert(0, HERE)
import truthlib  # noqa: E402


def main():
    scen, out_jsonl, lcm_path, outdir = sys.argv[1:5]
    core_csv = sys.argv[5] if len(sys.argv) > 5 else None
    meta = json.load(open(os.path.join(scen, "meta.json")))
    sensors = meta["sensors"]
    # The rig's sensor tree: base_ft above ui_ft and ee_ft.
    children = {"base_ft": ["ui_ft", "ee_ft"], "ui_ft": [], "ee_ft": []}
    truth = {}
    for line in open(os.path.join(scen, "truth.jsonl")):
        d = json.loads(line)
        if d["k"] % 8 == 0:
            truth[d["k"]] = d
    # The residuals converge to the first-order filtered truth: the error
    # figures compare with that (the plot shows the raw truth).
    _, kgain = truthlib.gains(os.path.join(REPO, "config", "rig.yaml"))
    tt_all, _, ext_all, _, _ = truthlib.load_truth(os.path.join(scen, "truth.jsonl"))
    dt = 1.0 / meta["rate_hz"]
    ext_f = {s: truthlib.filtered(v, kgain[s], dt) for s, v in ext_all.items()}
    est = {}
    for line in open(out_jsonl):
        d = json.loads(line)
        if d.get("type") == "residual" and d["tick"] % 8 == 0:
            est[d["tick"]] = {s["name"]: np.array(s["r_base"]) for s in d["sensors"]}
    ticks = sorted(k for k in truth if k in est)
    t = np.array([truth[k]["t"] for k in ticks])

    contacts = {}  # tick -> list of (segment, link, point, flags)
    try:
        import lcm
        from contactd import contacts_t
        for ev in lcm.EventLog(lcm_path, "r"):
            if ev.channel != "CONTACTD_CONTACTS":
                continue
            m = contacts_t.decode(ev.data)
            contacts[m.tick] = [(c.segment, c.link, np.array(c.point_base), c.flags) for c in m.contacts]
    except Exception as e:  # the figure still shows the forces
        print(f"multi_contact: no contacts read from {lcm_path}: {e}")

    fig, ax = plt.subplots(3, 1, figsize=(10, 11), sharex=True)
    summary = {"segments": {}, "contact_messages": len(contacts)}
    for i, s in enumerate(sensors):
        seg_est = np.array([est[k][s] - sum((est[k][c] for c in children[s]), np.zeros(6)) for k in ticks])
        seg_true = np.array([truth[k]["segments"][s] for k in ticks])
        seg_filt = np.array([ext_f[s][k] - sum((ext_f[c][k] for c in children[s]), np.zeros(6)) for k in ticks])
        fe = np.linalg.norm(seg_est[:, :3], axis=1)
        ft = np.linalg.norm(seg_true[:, :3], axis=1)
        ax[0].plot(t, ft, f"C{i}", lw=2.5, alpha=0.5, label=f"{s}: true |f|")
        ax[0].plot(t, fe, f"C{i}", lw=1, label=f"{s}: contactd |f|")
        e = np.linalg.norm(seg_est[:, :3] - seg_filt[:, :3], axis=1)
        summary["segments"][s] = {"force_error_max": float(e.max()), "force_error_rms": float(np.sqrt(np.mean(e ** 2)))}
    ax[0].set_ylabel("N")
    ax[0].set_title("segment external force: contactd (offline replay of the CAN log) vs truth")
    ax[0].legend(ncol=3, fontsize=8)

    # Found points: (t, segment, point, true point) from the daemon's contacts,
    # or else from the in-process core run.
    found = []
    source = "contactd --replay (contacts_t)"
    for k in ticks:
        tp = {c["segment"]: np.array(c["point_base"]) for c in truth[k]["contacts"]}
        for (seg, link, p, flags) in contacts.get(k, []):
            if flags & 1 and seg in tp:
                found.append((truth[k]["t"], seg, p, tp[seg]))
    if not contacts and core_csv and os.path.exists(core_csv):
        source = "core step in process (paper_multi; the daemon published no contacts)"
        data = np.genfromtxt(core_csv, delimiter=",", names=True, dtype=None, encoding=None)
        for row in data:
            for seg in sensors:
                if int(row[f"{seg}_flags"]) & 2 and not math.isnan(row[f"{seg}_tx"]):
                    found.append((float(row["t"]), seg,
                                  np.array([row[f"{seg}_px"], row[f"{seg}_py"], row[f"{seg}_pz"]], dtype=float),
                                  np.array([row[f"{seg}_tx"], row[f"{seg}_ty"], row[f"{seg}_tz"]], dtype=float)))
    summary["points_from"] = source
    errs = {}
    for (tt_, seg, p, tp) in found:
        errs.setdefault(seg, []).append((tt_, 1000 * float(np.linalg.norm(p - tp)), p, tp))
    for i, s in enumerate(sensors):
        tt = [truth[k]["t"] for k in ticks for c in truth[k]["contacts"] if c["segment"] == s]
        pp = [c["point_base"] for k in ticks for c in truth[k]["contacts"] if c["segment"] == s]
        if pp:
            pp = np.array(pp)
            for j, axis in enumerate("xyz"):
                ax[1].plot(tt, pp[:, j], f"C{i}", lw=4, alpha=0.3,
                           label=f"{s} true point" if j == 0 else None)
        if s in errs:
            e = errs[s]
            pe = np.array([x[2] for x in e])
            for j in range(3):
                ax[1].plot([x[0] for x in e], pe[:, j], f"C{i}.", ms=2,
                           label=f"{s} found point" if j == 0 else None)
            ax[2].semilogy([x[0] for x in e], [max(x[1], 1e-3) for x in e], f"C{i}.", ms=2, label=s)
            v = np.array([x[1] for x in e])
            summary["segments"][s].update({"point_error_mm_median": float(np.median(v)),
                                           "point_error_mm_p90": float(np.percentile(v, 90)),
                                           "point_error_mm_max": float(np.max(v)),
                                           "localized_samples": len(v)})
    ax[1].set_ylabel("m (x, y, z in base)")
    ax[1].set_title(f"contact points (x, y, z) found vs truth; found by: {source}", fontsize=9)
    ax[1].legend(ncol=3, fontsize=8)
    ax[2].set_ylabel("point error [mm]")
    ax[2].set_xlabel("t [s]")
    if errs:
        ax[2].legend()
    fig.tight_layout()
    png = os.path.join(outdir, "multi_contact.png")
    fig.savefig(png, dpi=90)
    json.dump(summary, open(os.path.join(outdir, "multi_contact.json"), "w"), indent=1)
    print("\nmulti-contact (tests/scenarios/multi_contact.yaml): segment forces from contactd --replay,")
    print(f"contact points from {source}:")
    for s, v in summary["segments"].items():
        extra = (f", point error median {v['point_error_mm_median']:.2f} mm, p90 {v['point_error_mm_p90']:.2f} mm,"
                 f" max {v['point_error_mm_max']:.2f} mm over {v['localized_samples']} samples"
                 if "point_error_mm_median" in v else ", no localized contact published")
        print(f"  {s:8s} segment force error (vs filtered truth) max {v['force_error_max']:.3f} N,"
              f" rms {v['force_error_rms']:.3f} N{extra}")
    print(f"plot: {png}")


if __name__ == "__main__":
    main()
