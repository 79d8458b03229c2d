#!/usr/bin/python3
"""Compares two ensembles of sweep cases (docs/PERFORMANCE.md, "Time to a packing").

    scripts/ensemble_table.py OFF_RESULTS.csv ON_RESULTS.csv [MORE_ON_RESULTS.csv ...]

Each file is a sweep's results.csv (`sedpack sweep FILE --collect`). The first holds the cases
with the methods off (a `run.sleep` column equal to false, or no such column), the others the
cases with them on. Cases are grouped by aspect ratio, friction and viscosity; for each group
and each of packing fraction, contact number and chi it prints mean +- standard error (n seeds)
of both ensembles and their difference in units of the combined standard error, and the mean
wall time and simulated time of both.
"""
import csv
import math
import statistics
import sys


def read(paths, on):
    """Rows with the methods off (on = False: run.sleep absent or false) or on (on = True:
    run.sleep absent or true; a file without the column has them as its [set] sets them)."""
    rows = []
    for path in paths:
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                sleep = r.get("run.sleep", "true" if on else "false").lower() == "true"
                if sleep == on:
                    rows.append(r)
    return rows


def key(r):
    return (float(r.get("particles.aspect_ratio", "nan")), float(r.get("contact.friction", "nan")),
            r.get("fluid.viscosity", ""))


def stats(values):
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return math.nan, math.nan, 0
    if len(v) == 1:
        return v[0], math.nan, 1
    return statistics.mean(v), statistics.stdev(v) / math.sqrt(len(v)), len(v)


def num(r, name):
    s = r.get(name, "")
    return float(s) if s not in ("", None) else math.nan


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    off = read(sys.argv[1:2], False)
    on = read(sys.argv[2:], True)
    groups = sorted({key(r) for r in off} | {key(r) for r in on})
    print("| alpha | mu | quantity | off: mean +- se (n) | on: mean +- se (n) | (on - off) / se |")
    print("|---|---|---|---|---|---|")
    for g in groups:
        a = [r for r in off if key(r) == g]
        b = [r for r in on if key(r) == g]
        for q in ("packing_fraction", "contact_number", "chi", "sim_time", "wall_seconds"):
            ma, sa, na = stats([num(r, q) for r in a])
            mb, sb, nb = stats([num(r, q) for r in b])
            if na == 0 and nb == 0:
                continue
            se = math.hypot(sa, sb)
            z = (mb - ma) / se if se > 0 else math.nan
            print(f"| {g[0]:g} | {g[1]:g} | {q} | {ma:.4f} +- {sa:.4f} ({na}) | "
                  f"{mb:.4f} +- {sb:.4f} ({nb}) | {z:+.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
