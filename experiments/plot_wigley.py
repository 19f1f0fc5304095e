#!/usr/bin/env python3
"""Wave-resistance coefficient of the Wigley hull against the Froude number:
the runs of experiments/wigley_sweep (DIR/fr_*/summary.json, written by
`rowflow simulate`) beside the towing-tank measurements of
experiments/data/wigley_cw_measured.csv and Michell's thin-ship integral
for the same hull.

Usage: plot_wigley.py SWEEP_DIR
Writes SWEEP_DIR/cw_vs_froude.csv (per run: Fr, C_w computed, C_w measured
at that Fr, relative difference) and SWEEP_DIR/cw_vs_froude.png, and prints
the table.
"""
import csv
import glob
import json
import os
import sys

import math

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

MEASURED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "wigley_cw_measured.csv")


def read_measured():
    """{facility: [(Fr, C_w)]} in increasing Fr."""
    out = {}
    with open(MEASURED, newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        for r in rows:
            out.setdefault(r["facility"], []).append((float(r["froude_number"]), float(r["cw"])))
    for v in out.values():
        v.sort()
    return out


def interpolate(points, fr):
    """Linear interpolation of C_w at fr, or None outside the measured range."""
    for (f0, c0), (f1, c1) in zip(points, points[1:]):
        if f0 <= fr <= f1:
            return c0 + (c1 - c0) * (fr - f0) / (f1 - f0)
    return None


def michell_cw(fr, length_m, breadth_m, draft_m, area_m2, gravity_m_s2=9.81):
    """Michell's thin-ship wave resistance of the Wigley hull, as C_w on its
    design wetted area: R = 4 rho g^2 / (pi U^2) int_1^inf |I(l)|^2 l^2 /
    sqrt(l^2 - 1) dl with I = int int dy/dx exp(k0 l^2 z) exp(i k0 l x) dx dz,
    k0 = g / U^2, l = 1 + w^2 removing the singularity at l = 1."""
    u = fr * math.sqrt(gravity_m_s2 * length_m)
    k0 = gravity_m_s2 / u ** 2
    x = np.linspace(-length_m / 2, length_m / 2, 801)
    z = np.linspace(-draft_m, 0.0, 401)
    slope_x = -4 * breadth_m * x / length_m ** 2          # d(half-breadth)/dx / (1 - zeta^2)
    section = 1 - (z / draft_m) ** 2
    w = np.linspace(0.0, (60.0 / (k0 * draft_m)) ** 0.25, 2000)
    lam = 1 + w ** 2
    ix = np.trapz(slope_x[None, :] * np.exp(1j * k0 * lam[:, None] * x[None, :]), x, axis=1)
    iz = np.trapz(section[None, :] * np.exp(k0 * lam[:, None] ** 2 * z[None, :]), z, axis=1)
    integrand = np.abs(ix * iz) ** 2 * lam ** 2 * 2 / np.sqrt(lam + 1)
    rho = 1000.0
    r_n = 4 * rho * gravity_m_s2 ** 2 / (math.pi * u ** 2) * np.trapz(integrand, w)
    return r_n / (0.5 * rho * u ** 2 * area_m2)


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    sweep = argv[1]
    runs = []
    hull, area_m2 = None, None
    for path in sorted(glob.glob(os.path.join(sweep, "fr_*", "summary.json"))):
        with open(path) as f:
            summary = json.load(f)
        out = summary.get("outputs", {})
        hull = summary.get("options", {}).get("hull", hull)
        if "wave_resistance_coefficient" not in out:
            print(f"{path}: no outputs.wave_resistance_coefficient (run failed?)", file=sys.stderr)
            continue
        area_m2 = out["reference_area_m2"]
        runs.append((out["froude_number"], out["wave_resistance_coefficient"],
                     out["wave_resistance_N"], out["wave_resistance_std_N"]))
    if not runs:
        print(f"{sweep}: no fr_*/summary.json with a wave resistance", file=sys.stderr)
        return 2
    measured = read_measured()
    table = []
    for fr, cw, r_n, std_n in runs:
        values = [v for v in (interpolate(p, fr) for p in measured.values()) if v is not None]
        cw_meas = sum(values) / len(values) if values else None
        rel = cw / cw_meas - 1 if cw_meas else None
        table.append((fr, cw, r_n, std_n, cw_meas, rel))
    with open(os.path.join(sweep, "cw_vs_froude.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["froude_number", "cw_computed", "wave_resistance_N", "wave_resistance_std_N",
                    "cw_measured_mean_of_facilities", "relative_difference"])
        for row in table:
            w.writerow(["" if v is None else f"{v:.6g}" for v in row])
    print(f"{'Fr':>6} {'C_w x1e3':>9} {'R_w N':>8} {'std N':>7} {'measured x1e3':>14} {'diff':>8}")
    for fr, cw, r_n, std_n, cm, rel in table:
        ms = f"{cm * 1e3:14.3f}" if cm else f"{'(none)':>14}"
        rs = f"{100 * rel:+7.1f}%" if rel is not None else f"{'':>8}"
        print(f"{fr:6.3f} {cw * 1e3:9.3f} {r_n:8.3f} {std_n:7.3f} {ms} {rs}")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    markers = {"SRI": "s", "UT": "o"}
    for facility, pts in sorted(measured.items()):
        ax.plot([p[0] for p in pts], [1e3 * p[1] for p in pts], markers.get(facility, "^"),
                mfc="none", color="k", label=f"measured, {facility} (Kajitani et al. 1983)")
    ax.plot([r[0] for r in table], [1e3 * r[1] for r in table], "-*", color="tab:red", ms=10,
            label="rowflow")
    if hull and hull.get("shape") == "wigley":
        frs = np.linspace(0.2, 0.45, 60)
        ax.plot(frs, [1e3 * michell_cw(f, hull["length_m"], hull["breadth_m"], hull["draft_m"], area_m2)
                            for f in frs],
                "--", color="tab:blue", label="Michell thin-ship theory")
    ax.set_xlabel("Froude number U / sqrt(g L)")
    ax.set_ylabel("C_w x 1000 (on the wetted surface at rest)")
    ax.set_title("Wigley hull, fixed, wave resistance")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(sweep, "cw_vs_froude.png"), dpi=120)
    print(f"wrote {os.path.join(sweep, 'cw_vs_froude.csv')} and cw_vs_froude.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
