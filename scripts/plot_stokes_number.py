#!/usr/bin/python3
"""Phi, Z and chi against the Stokes number of the frictional (mu = 1000) sedimentations, per
aspect ratio and bed height, from committed per-case results (docs/REPRODUCTION.md, "Bed height
and the viscosity limit").

    /usr/bin/python3 scripts/plot_stokes_number.py OUT.png \\
        --bed "1.8 cm" docs/figures/quick/results.csv \\
        --bed "3.6 cm" docs/figures/slp_bed_height/cases docs/figures/slp_eta2/cases

Each --bed names a bed height and its sources: a sweep's results.csv (the rows with
contact.friction = 1000) or folders of case folders, each with a summary.json. Points are the
mean over seeds with the standard error (none for a single seed).

St = rho_p v_t d_v / (9 eta), with v_t the terminal speed of the equivalent sphere (diameter d_v)
from the Schiller-Naumann drag C_D = 24 / Re (1 + 0.15 Re^0.687): the particle Stokes number of
the settling, a measure of the inertia a grain brings to its contacts. Prints the table it plots.
"""
import argparse
import csv
import json
import math
import pathlib
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def terminal_speed(rho_p, rho_f, eta, g, d):
    """Schiller-Naumann terminal speed of a sphere of diameter d, by bisection on the balance."""
    weight = (rho_p - rho_f) * g * math.pi * d**3 / 6.0

    def excess(v):
        re = rho_f * v * d / eta
        cd = 24.0 / re * (1.0 + 0.15 * re**0.687)
        return weight - 0.5 * rho_f * v * v * cd * math.pi * d * d / 4.0

    lo, hi = 1e-12, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def stokes_number(cfg):
    p, f = cfg["particles"], cfg["fluid"]
    d = 2.0 * p["equivalent_radius"]
    v = terminal_speed(p["density"], f["density"], f["viscosity"], f["gravity"], d)
    return p["density"] * v * d / (9.0 * f["viscosity"])


def rows_of(source):
    """(alpha, eta, St, phi, Z, chi) of every mu = 1000 case of a results.csv or case folders."""
    path = pathlib.Path(source)
    out = []
    if path.is_file():
        # A results.csv holds the swept keys only: the other parameters are the defaults of the
        # quick study (demo.toml: r_v = 2 mm, rho_p = 2700, rho_f = 1000, g = 9.81).
        for r in csv.DictReader(open(path)):
            if float(r.get("contact.friction", 1000)) != 1000:
                continue
            cfg = {"particles": {"equivalent_radius": 2e-3, "density": 2700.0},
                   "fluid": {"density": 1000.0, "viscosity": float(r["fluid.viscosity"]),
                             "gravity": 9.81}}
            chi = float(r["chi"]) if r["chi"] else None
            out.append((float(r["particles.aspect_ratio"]), float(r["fluid.viscosity"]),
                        stokes_number(cfg), float(r["packing_fraction"]),
                        float(r["contact_number"]), chi))
        return out
    for summary in sorted(path.glob("*/summary.json")):
        s = json.load(open(summary))
        c = s["config"]
        if c["contact"]["friction"] != 1000:
            continue
        out.append((c["particles"]["aspect_ratio"], c["fluid"]["viscosity"], stokes_number(c),
                    s["packing_fraction"], s["contact_number"], s["chi"]))
    return out


def mean_sem(values):
    values = [v for v in values if v is not None]
    if not values:
        return None, None
    m = sum(values) / len(values)
    if len(values) < 2:
        return m, None
    var = sum((v - m) ** 2 for v in values) / (len(values) - 1)
    return m, math.sqrt(var / len(values))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="PNG to write")
    ap.add_argument("--bed", nargs="+", action="append", metavar=("LABEL", "SOURCE"),
                    required=True, help="a bed height's label and its sources")
    a = ap.parse_args()
    beds = []
    for spec in a.bed:
        if len(spec) < 2:
            sys.exit(f"--bed {spec[0]}: give at least one source")
        groups = defaultdict(list)
        for src in spec[1:]:
            for alpha, eta, st, phi, z, chi in rows_of(src):
                groups[(alpha, eta)].append((st, phi, z, chi))
        beds.append((spec[0], groups))
    alphas = sorted({k[0] for _, g in beds for k in g}, reverse=True)
    fig, axes = plt.subplots(3, len(alphas), figsize=(4.2 * len(alphas), 8.5), squeeze=False,
                             sharex=True)
    print("| bed | α | η [Pa s] | St | seeds | Φ | Z | χ |")
    print("|---|---|---|---|---|---|---|---|")
    for label, groups in beds:
        for col, alpha in enumerate(alphas):
            keys = sorted(k for k in groups if k[0] == alpha)
            if not keys:
                continue
            pts = []
            for k in keys:
                cases = groups[k]
                st = cases[0][0]
                phi, z, chi = (mean_sem([c[i] for c in cases]) for i in (1, 2, 3))
                pts.append((st, phi, z, chi, len(cases)))

                def fmt(ms, p):
                    m, e = ms
                    if m is None:
                        return "–"
                    return f"{m:.{p}f}" if e is None else f"{m:.{p}f} ± {e:.{p}f}"

                print(f"| {label} | {alpha:g} | {k[1]:g} | {st:.3g} | {len(cases)} | "
                      f"{fmt(phi, 4)} | {fmt(z, 2)} | {fmt(chi, 3)} |")
            for row, name in enumerate(("Φ", "Z", "χ")):
                xs = [p[0] for p in pts if p[1 + row][0] is not None]
                ys = [p[1 + row][0] for p in pts if p[1 + row][0] is not None]
                es = [p[1 + row][1] or 0.0 for p in pts if p[1 + row][0] is not None]
                if not xs:
                    axes[row][col].set_visible(row != 2 or alpha != 1.0)
                    continue
                axes[row][col].errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=label)
                axes[row][col].set_ylabel(name)
    for col, alpha in enumerate(alphas):
        axes[0][col].set_title(f"α = {alpha:g}, μ = 1000")
        axes[2][col].set_xlabel("St = ρ_p v_t d_v / (9 η)")
        for row in range(3):
            axes[row][col].set_xscale("log")
            axes[row][col].grid(True, alpha=0.3)
        axes[0][col].legend(title="bed height")
    fig.tight_layout()
    out = pathlib.Path(a.out)
    tmp = out.with_name(out.name + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(out)
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
