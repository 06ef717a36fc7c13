#!/usr/bin/env python3
"""Figures behind docs/thesis-notes.md, made from `hhv reference`: efficiency against α̂m at the
operating points of the thesis' Figures 4-9 … 4-11, and α̂m and efficiency per sample (4-1, 4-2,
4-5, 4-6) for the thesis' algorithm and the project's bounded search.

Usage: tools/thesis_figures.py [--hhv build/bin/hhv] [--cycles ../shared/cycles] [-o docs/figures]
"""
import argparse
import csv
import io
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PROFILES = [("4-9", 10, 0), ("4-10A", 2, 0), ("4-10B", 30, 0), ("4-11", 10, 1)]


def run(hhv, *args):
    r = subprocess.run([hhv, "reference", *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"thesis_figures: hhv reference {' '.join(args)} failed: {r.stderr.strip()}")
    return r.stdout


def profile_figure(hhv, out):
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, (figno, v, a) in zip(axes.flat, PROFILES):
        text = run(hhv, "--profile", f"{v},{a}", "--points", "1001")
        rows = list(csv.DictReader(io.StringIO(text.split("\n", 1)[1])))
        al = [float(r["alpha_hat_m"]) for r in rows]
        eta = [100 * float(r["efficiency"]) for r in rows]
        ok = [r["feasible"] == "1" for r in rows]
        ax.plot(al, eta, color="tab:blue", lw=1.5, label="overall efficiency Η")
        ax.plot([x for x, f in zip(al, ok) if not f], [e for e, f in zip(eta, ok) if not f], "x",
                color="tab:red", ms=3, label="violates g1–g3")
        ax.axhline(eta[0], color="gray", ls="--", lw=1, label=f"α̂m = 0: {eta[0]:.2f} %")
        ax.set_title(f"Fig. {figno}: v = {v} m/s, v̇ = {a} m/s²")
        ax.set_ylabel("Η (%)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    for ax in axes[1]:
        ax.set_xlabel("motor control input α̂m (–)")
    fig.suptitle("Efficiency against α̂m, thesis model as Appendix A codes it")
    fig.tight_layout()
    fig.savefig(out / "thesis-profiles.png", dpi=110)
    plt.close(fig)


def cycle_figure(hhv, cycles, name, label, out, tmp):
    series = {}
    for alg in ("thesis", "optimal"):
        path = tmp / f"{label}-{alg}.csv"
        run(hhv, "--cycle", str(cycles / name), "--algorithm", alg, "--samples", str(path))
        series[alg] = list(csv.DictReader(path.open()))
    t = [float(r["time_s"]) for r in series["thesis"]]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax1.plot(t, [100 * float(r["conventional_efficiency"]) for r in series["thesis"]], color="gray",
             lw=1, label="conventional (α̂m = 0)")
    ax1.plot(t, [100 * float(r["efficiency"]) for r in series["thesis"]], color="tab:blue", lw=1,
             label="hybrid, Appendix C algorithm")
    ax1.plot(t, [100 * float(r["efficiency"]) for r in series["optimal"]], color="tab:orange",
             lw=0.8, ls=":", label="hybrid, bounded search (best feasible α̂m)")
    ax1.set_ylabel("Η (%)")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax1.set_title(f"{label}: vehicle efficiency (cf. thesis Fig. {'4-1' if label == 'NYCC' else '4-5'})")
    ax2.plot(t, [float(r["alpha_hat_m"]) for r in series["thesis"]], ".", color="tab:blue", ms=4,
             label="Appendix C algorithm")
    ax2.plot(t, [float(r["alpha_hat_m"]) for r in series["optimal"]], "x", color="tab:orange",
             ms=3, label="bounded search")
    ax2.set_ylabel("α̂m (–)")
    ax2.set_xlabel("time (s)")
    ax2.set_ylim(-0.05, 1.05)
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    ax2.set_title(f"{label}: CVT control input (cf. thesis Fig. {'4-2' if label == 'NYCC' else '4-6'})")
    fig.tight_layout()
    fig.savefig(out / f"thesis-{label.lower()}.png", dpi=110)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hhv", default="build/bin/hhv")
    p.add_argument("--cycles", default="../shared/cycles", type=Path)
    p.add_argument("-o", "--out", default="docs/figures", type=Path)
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    profile_figure(args.hhv, args.out)
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        for name, label in (("nycccol.txt", "NYCC"), ("hwycol.txt", "HWFET")):
            if not (args.cycles / name).exists():
                sys.exit(f"thesis_figures: {args.cycles / name} absent (EPA cycles in ../shared/cycles)")
            cycle_figure(args.hhv, args.cycles, name, label, args.out, Path(d))
    print(f"wrote {args.out}/thesis-profiles.png, thesis-nycc.png, thesis-hwfet.png")


if __name__ == "__main__":
    main()
