#!/usr/bin/python3
"""The Phi_SLP study's table in Markdown (docs/REPRODUCTION.md, "The Phi_SLP study").

    /usr/bin/python3 scripts/slp_table.py RESULTS_MEAN.csv [MORE_RESULTS_MEAN.csv ...]

Each file is a sweep's results_mean.csv (`sedpack sweep FILE --collect`, mean and standard
error over seeds). Prints one row per friction, aspect ratio and viscosity present (friction and
viscosity taken from the file's columns, or from the `mu=...`/`eta=...` given as
`FILE:mu=1000`), sorted by friction, then aspect ratio from 1 down, then viscosity: the number of
seeds and Phi, Z, chi, S2 as mean +- standard error (the mean alone for one seed; "-" for
spheres, which have no chi or S2). Exit status 2 on a missing or malformed file.
"""
import csv
import math
import re
import sys

ALPHA, MU, ETA = "particles.aspect_ratio", "contact.friction", "fluid.viscosity"
FIGURES = [("packing_fraction", 4), ("contact_number", 2), ("chi", 3), ("s2", 3)]


def cell(row, name, digits):
    mean, sem = row.get(name + "_mean", ""), row.get(name + "_sem", "")
    if mean == "":
        return "–"
    text = f"{float(mean):.{digits}f}"
    if sem != "" and not math.isnan(float(sem)):
        text += f" ± {float(sem):.{digits}f}"
    return text


FIXED = re.compile(r"^(.*):((?:(?:mu|eta|alpha)=[^,=:]+,?)+)$")


def read(arg):
    """The rows of one results_mean.csv, `PATH` or `PATH:mu=1000[,eta=...]`."""
    m = FIXED.match(arg)
    path, fixed = (m.group(1), m.group(2)) if m else (arg, "")
    extra = {}
    for item in filter(None, fixed.split(",")):
        key, _, value = item.partition("=")
        extra[{"mu": MU, "eta": ETA, "alpha": ALPHA}[key]] = value
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in extra.items():
            r.setdefault(k, v)
        for k in (ALPHA, MU, ETA, "n_seeds"):
            if k not in r:
                raise ValueError(f"{path}: no column {k} (give it as {path}:mu=... or eta=...)")
        for name, _ in FIGURES:
            if name + "_mean" not in r:
                raise ValueError(f"{path}: no column {name}_mean (not a results_mean.csv?)")
        try:
            for k in (ALPHA, MU, ETA):
                float(r[k])
            for name, _ in FIGURES:
                for v in (r[name + "_mean"], r.get(name + "_sem", "")):
                    if v != "":
                        float(v)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from e
    return rows


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip(), file=sys.stdout if len(argv) > 1 else sys.stderr)
        return 0 if len(argv) > 1 else 2
    try:
        rows = [r for a in argv[1:] for r in read(a)]
    except (OSError, ValueError) as e:
        print(f"slp_table.py: {e}", file=sys.stderr)
        return 2
    rows.sort(key=lambda r: (float(r[MU]), -float(r[ALPHA]), float(r[ETA])))
    print("| μ | α | η [Pa s] | seeds | Φ | Z | χ | S₂ |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        cells = [cell(r, name, d) for name, d in FIGURES]
        print(f"| {float(r[MU]):g} | {float(r[ALPHA]):g} | {float(r[ETA]):g} | {r['n_seeds']} | "
              + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
