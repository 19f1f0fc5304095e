#!/usr/bin/env python3
"""Phase-speed error against k h: the measured standing waves of
tests/dispersion_test (ROWFLOW_DISPERSION_CSV=FILE) and the compact scheme's
semi-discrete prediction (solver/flow/layer_dispersion.h).

Usage: plot_dispersion.py DISPERSION.csv OUT.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    rows = []
    with open(argv[1], newline="") as f:
        for r in csv.DictReader(f):
            rows.append((r["kind"], float(r["kh"]), int(r["layers"]), 100 * float(r["phase_speed_error"])))
    if not rows:
        print(f"{argv[1]}: no rows", file=sys.stderr)
        return 2
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colours = {0: "tab:gray", 1: "tab:blue", 2: "tab:orange", 3: "tab:green"}
    for layers in (1, 2, 3):
        pts = sorted((kh, e) for k, kh, n, e in rows if k == "predicted" and n == layers)
        if pts:
            ax.plot(*zip(*pts), color=colours[layers], lw=1, label=f"{layers} layer(s), semi-discrete")
    for layers in (0, 1, 2, 3):
        pts = sorted((kh, e) for k, kh, n, e in rows if k == "measured" and n == layers)
        if pts:
            label = "hydrostatic, measured" if layers == 0 else f"{layers} layer(s), measured"
            ax.plot(*zip(*pts), "o" if layers else "x", color=colours[layers], label=label)
    ax.axhspan(-2, 2, color="0.9", zorder=0, label="target ±2 % (k h ≤ π)")
    ax.axvline(3.14159, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("k h")
    ax.set_ylabel("phase-speed error c/c_exact − 1 (%)")
    ax.set_ylim(-20, 20)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("Standing waves, ω² = g k tanh(k h)")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    print(f"wrote {argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
