#!/usr/bin/python3
"""Plots the batch-settling study of docs/FLUID.md.

Usage: scripts/plot_batch_settling.py TABLE.csv OUT.png [V_T]

TABLE.csv is what `SEDPACK_BATCH_CSV=TABLE.csv build/tests/test_physics
--gtest_filter='*LongRichardson*'` writes (columns voidage, phi, eps_cells, speed; '#' lines hold
the fits). V_T is the single-grain terminal velocity used to scale the speeds (default: the
quiescent Hoelzer-Sommerfeld value for r_v = 2 mm, rho_p = 2700, eta = 1 Pa s: 0.0143785 m/s).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def fit(points):
    xs = [math.log(1.0 - p) for p, _ in points]
    ys = [math.log(v) for _, v in points]
    m = len(xs)
    sx, sy = sum(xs), sum(ys)
    sxx = sum(x * x for x in xs)
    sxy = sum(x * y for x, y in zip(xs, ys))
    n = (m * sxy - sx * sy) / (m * sxx - sx * sx)
    return n, math.exp((sy - n * sx) / m)


def main():
    table, out = sys.argv[1], sys.argv[2]
    vt = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0143785
    data = {}
    with open(table) as f:
        for row in csv.reader(line for line in f if not line.startswith("#")):
            if row[0] == "voidage":
                continue
            data.setdefault(row[0], []).append((float(row[1]), float(row[3])))
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    eps = [1.0 - 0.02 * k for k in range(0, 19)]
    styles = {"di_felice": ("o", "C0", 4.65, "Richardson-Zaki n = 4.65"),
              "none": ("s", "C1", 2.0, "closure without correction, n = 2")}
    for name, pts in sorted(data.items()):
        marker, colour, n_ref, label = styles[name]
        n, v0 = fit(pts)
        ax.loglog([1.0 - p for p, _ in pts], [v / vt for _, v in pts], marker, color=colour,
                  label=f"voidage = \"{name}\": fit n = {n:.2f}")
        ax.loglog(eps, [(v0 / vt) * e ** n for e in eps], "-", color=colour, lw=0.8)
        ax.loglog(eps, [e ** n_ref for e in eps], "--", color=colour, lw=0.8, label=label)
    ax.set_xlabel("fluid fraction eps = 1 - phi")
    ax.set_ylabel("settling speed / single-grain v_t")
    ax.set_title("Batch settling, Stokes model (3 cm box, eta = 1 Pa s)")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    main()
