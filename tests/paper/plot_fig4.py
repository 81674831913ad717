#!/usr/bin/env python3
"""Plots of the decoupling experiment (the paper's Fig. 4) from paper_fig4's
output: estimated and true external wrenches at the end-effector and base
sensors for the extended observer and the acceleration-based baseline, the
joint-5 disturbance, and the arm's path (Jacobian conditioning).

    plot_fig4.py PAPERDIR   (reads fig4.json, fig4_series.csv, rate16k/fig4.json)
"""
import json
import os
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    d = sys.argv[1]
    summary = json.load(open(os.path.join(d, "fig4.json")))
    data = np.genfromtxt(os.path.join(d, "fig4_series.csv"), delimiter=",", names=True)
    t = data["t"]

    fig, ax = plt.subplots(7, 1, figsize=(10, 17), sharex=True)
    ax[0].plot(t, data["tau_ext5"], "k", lw=2, label="true $\\tau_{ext,5}$")
    ax[0].plot(t, data["r5_ext"], "C0--", label="joint-5 residual (both methods)")
    ax[0].set_ylabel("N m")
    ax[0].set_title("Disturbance: 10 N m sinusoid on joint 5 (internal to the arm: true sensor wrenches are 0)")
    ax[0].legend(loc="upper right")
    rows = [("ee", "f", "end-effector force", "N"), ("ee", "m", "end-effector moment", "N m"),
            ("base", "f", "base force", "N"), ("base", "m", "base moment", "N m")]
    for i, (s, q, title, unit) in enumerate(rows, start=1):
        a = ax[i]
        for j, c in enumerate("xyz"):
            col = f"{q}{c}"
            a.plot(t, data[f"baseline_{s}_{col}"], f"C{j}", lw=1, alpha=0.8, label=f"baseline {col}")
            a.plot(t, data[f"extended_{s}_{col}"], f"C{j}", lw=2.5, ls=":", label=f"extended {col}")
        a.plot(t, data[f"truth_{s}_{q}x"], "k", lw=1, label="truth (all axes)")
        a.set_ylabel(unit)
        a.set_title(f"{title}: estimate vs truth")
        a.legend(loc="upper right", ncol=4, fontsize=7)
    ax[5].plot(t, data["smin"], "C3", label="smallest singular value of J (TCP)")
    ax[5].set_ylabel("$\\sigma_{min}$")
    a2 = ax[5].twinx()
    a2.plot(t, data["cond"], "C4", alpha=0.6, label="condition number")
    a2.set_yscale("log")
    a2.set_ylabel("cond(J)")
    ax[5].set_title("Path: from the minimum-condition-number configuration across a singularity")
    ax[5].legend(loc="upper left")
    for j in range(1, 8):
        ax[6].plot(t, data[f"q{j}"], label=f"q{j}")
    ax[6].set_ylabel("rad")
    ax[6].set_title("joint trajectory")
    ax[6].legend(ncol=7, fontsize=8)
    ax[6].set_xlabel("t [s]")
    fig.tight_layout()
    out = os.path.join(d, "fig4.png")
    fig.savefig(out, dpi=90)

    # Error magnitudes on a log scale: the extended observer's sit at the
    # discretisation level, the baseline's follow the configuration.
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for a, s, title in ((ax[0], "ee", "end-effector sensor"), (ax[1], "base", "base sensor")):
        for meth, sty in (("baseline", "C1"), ("extended", "C0")):
            ef = np.sqrt(sum((data[f"{meth}_{s}_f{c}"] - data[f"truth_{s}_f{c}"]) ** 2 for c in "xyz"))
            em = np.sqrt(sum((data[f"{meth}_{s}_m{c}"] - data[f"truth_{s}_m{c}"]) ** 2 for c in "xyz"))
            a.semilogy(t, ef + 1e-12, sty, label=f"{meth}: |force error| [N]")
            a.semilogy(t, em + 1e-12, sty, ls="--", label=f"{meth}: |moment error| [N m]")
        a.set_title(f"{title}: error against ground truth")
        a.legend(loc="lower right", fontsize=8)
    ax[1].set_xlabel("t [s]")
    fig.tight_layout()
    out2 = os.path.join(d, "fig4_errors.png")
    fig.savefig(out2, dpi=90)

    keys = ["ee_force_max", "ee_moment_max", "base_force_max", "base_moment_max",
            "ee_force_rms", "ee_moment_rms", "base_force_rms", "base_moment_rms"]
    print("\nbuild/paper/fig4.json (errors against ground truth, N and N m):")
    print(f"  {'':16s}" + "".join(f"{m:>14s}" for m in ("extended", "baseline", "ratio")))
    for k in keys:
        e, b = summary["extended"][k], summary["baseline"][k]
        print(f"  {k:16s}{e:14.3e}{b:14.3e}{b / e if e > 0 else float('inf'):14.0f}")
    conv = os.path.join(d, "rate16k", "fig4.json")
    if os.path.exists(conv):
        s16 = json.load(open(conv))
        print("\nsame scenario at 16 kHz (observer and controller step halved):")
        for k in ("ee_force_max", "base_force_max"):
            print(f"  {k:16s} extended {summary['extended'][k]:.3e} -> {s16['extended'][k]:.3e}"
                  f" (x{summary['extended'][k] / s16['extended'][k]:.2f}),"
                  f" baseline {summary['baseline'][k]:.3e} -> {s16['baseline'][k]:.3e}")
    print(f"\nplots: {out}, {out2}")


if __name__ == "__main__":
    main()
