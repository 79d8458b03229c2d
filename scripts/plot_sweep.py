#!/usr/bin/python3
"""Figures of a sedpack sweep: the paper's Figures 2-4 and chi against Phi.

Usage: scripts/plot_sweep.py OUT [--summaries DIR ...]
       scripts/plot_sweep.py OUT --y FIGURE [--x KEY] [--curves KEY] [--logx] [--summaries DIR ...]

Reads OUT/results_mean.csv (seed means and standard errors) and OUT/results.csv (one row per
case), both written by `sedpack sweep`, and writes into OUT, each as PNG and SVG:
  fig2_packing_fraction   packing fraction Phi against aspect ratio alpha, one curve per eta
  fig3_contact_number     contact number Z against alpha
  fig4a_chi_mu0           orientational order chi against alpha, for mu = 0
  fig4b_chi_mu1000        chi against alpha, for mu = 1000 (other mu: the name says which)
  chi_vs_phi              chi against Phi for every case (colour: alpha)
When the sweep does not vary alpha, Figures 2-4 put the first swept key that it varies on the x
axis instead. With --y, only one figure: FIGURE (a column of results_mean.csv without _mean,
e.g. packing_fraction, chi, s2) against the swept key --x (default: as Figures 2-4), one curve
per value of --curves and of every other swept key, named FIGURE_vs_X[_by_CURVES]; --logx puts
the x axis on a logarithmic scale.
A swept key whose values are not numbers (a list such as particles.axis_ratios) puts its
values side by side on the x axis, in the table's order, each labelled by its value.
Error bars are standard errors over seeds. Line style and marker tell mu apart (mu = 0 dashed,
open circles; mu = 1000 solid, filled squares), colour tells eta apart. Keys that the sweep did
not vary (e.g. only one mu) are taken from the summary.json config of one of the sweep's cases
(as results.csv lists them), in OUT, else in a --summaries folder of case folders (as `sedpack
sweep --collect --summaries DIR` passes them). With several mu values
other than 0 and 1000, fig4a shows the smallest and fig4b the largest (the title says which); a
fig4 with no cases is not written. Spheres (alpha = 1) have no chi: they are left out of the chi
figures. Uses Debian's /usr/bin/python3 (matplotlib with the Agg backend, numpy).
Exit status: 0 on success, 2 on missing or malformed input.
"""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.cm  # noqa: E402
import matplotlib.colors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

ALPHA, MU, ETA, SEED = "particles.aspect_ratio", "contact.friction", "fluid.viscosity", "run.seed"
FIGURES = ["packing_fraction", "contact_number", "contact_number_no_rattlers", "chi", "s2", "qzz",
           "settled", "sim_time", "wall_seconds", "n_particles", "n_in_slab"]


class InputError(Exception):
    """Missing or malformed sweep output; the message names the file."""


def read_csv(path):
    if not os.path.isfile(path):
        raise InputError(f"missing file '{path}' (run `sedpack sweep SWEEP.toml --collect` first)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise InputError(f"'{path}' has no rows")
    return rows


def number(text):
    """A CSV field as a float; NaN for an empty field (null in summary.json)."""
    if text is None or text == "":
        return math.nan
    try:
        return float(text)
    except ValueError as e:
        raise InputError(f"not a number: '{text}'") from e


def is_number(text):
    try:
        float(text)
        return True
    except (TypeError, ValueError):
        return False


def fixed_values(out, cases, summaries=()):
    """Values of alpha, mu and eta from a case's config, for the keys the sweep did not vary:
    the first readable summary.json of one of this sweep's `cases` (folder names, as in
    results.csv) in OUT, else in the `summaries` folders (folders of other sweeps beside them
    are never read: their keys may differ)."""
    key_path = {ALPHA: ("particles", "aspect_ratio"), MU: ("contact", "friction"),
                ETA: ("fluid", "viscosity")}
    for case in cases:
        for folder in (out, *summaries):
            path = os.path.join(folder, case, "summary.json")
            try:
                with open(path) as f:
                    config = json.load(f)["config"]
                return {k: float(config[a][b]) for k, (a, b) in key_path.items()}
            except (OSError, KeyError, ValueError, TypeError):
                continue
    return {}


class Sweep:
    """The two tables with alpha, mu and eta always present (filled in when not swept)."""

    def __init__(self, out, summaries=()):
        self.mean = read_csv(os.path.join(out, "results_mean.csv"))
        self.cases = read_csv(os.path.join(out, "results.csv"))
        header = list(self.mean[0].keys())
        self.swept = header[: header.index("n_seeds")]
        fixed = fixed_values(out, [row.get("case", "") for row in self.cases], summaries)
        for table in (self.mean, self.cases):
            for row in table:
                for key in (ALPHA, MU, ETA):
                    if key not in row:
                        row[key] = fixed.get(key, math.nan)
        # The x axis of the standard figures: alpha, unless the sweep does not vary it; then the
        # first swept key (other than the seed) that takes several values.
        varied = [k for k in self.swept if k != SEED and len({r[k] for r in self.mean}) > 1]
        self.x = ALPHA if ALPHA in varied or not varied else varied[0]
        # Other swept keys (domain.width, ...) split the curves too; they go into the labels.
        self.extra = [k for k in self.swept if k not in (ALPHA, MU, ETA, SEED, self.x)]
        self.mus = sorted({number(r[MU]) for r in self.mean})
        self.etas = sorted({number(r[ETA]) for r in self.mean})
        # Swept keys whose values are not numbers (a list such as particles.axis_ratios, a
        # string): placed at 0, 1, 2, ... in the order of results_mean.csv, labelled by value.
        self.categories = {}
        for k in self.swept:
            labels = list(dict.fromkeys(r[k] for r in self.mean))
            if any(not is_number(v) for v in labels):
                self.categories[k] = {v: float(n) for n, v in enumerate(labels)}

    def xval(self, key, text):
        """Where a value of the swept key goes on an x axis."""
        return self.categories[key][text] if key in self.categories else number(text)

    def label_axis(self, ax, key):
        """Tick labels for a key placed by category."""
        if key in self.categories:
            ax.set_xticks(list(self.categories[key].values()))
            ax.set_xticklabels(list(self.categories[key].keys()))

    def curves(self, mu):
        """{(eta, extras): rows sorted by x} for one friction coefficient (eta is NaN when it is
        the x axis)."""
        out = {}
        for r in self.mean:
            if number(r[MU]) != mu:
                continue
            eta = math.nan if self.x == ETA else number(r[ETA])
            key = (eta, tuple(r[k] for k in self.extra))
            out.setdefault(key, []).append(r)
        for rows in out.values():
            rows.sort(key=lambda r: self.xval(self.x, r[self.x]))
        return dict(sorted(out.items(), key=lambda kv: (str(kv[0][0]), kv[0][1])))


def fmt(v):
    return "?" if isinstance(v, float) and math.isnan(v) else f"{v:g}"


def mu_style(mu, mus):
    """mu = 0: dashed, open circles; mu = 1000: solid, filled squares; others: further styles."""
    if mu == 0:
        return {"linestyle": "--", "marker": "o", "fillstyle": "none"}
    if mu == 1000:
        return {"linestyle": "-", "marker": "s", "fillstyle": "full"}
    others = [m for m in mus if m not in (0, 1000)]
    extra = [("-.", "^"), (":", "D"), ("-", "v"), ("--", "P")]
    ls, mk = extra[others.index(mu) % len(extra)]
    return {"linestyle": ls, "marker": mk, "fillstyle": "full"}


def eta_colour(eta, etas):
    cmap = plt.get_cmap("viridis")
    k = etas.index(eta) if eta in etas else 0
    return cmap(0.0 if len(etas) < 2 else 0.9 * k / (len(etas) - 1))


def save(fig, out, name):
    """PNG and SVG, each written to a temporary file first and renamed (never half-written).

    The same tables give the same bytes: no date in the files' metadata, and the SVG's element
    ids hashed with a fixed salt (matplotlib's default salt is random per process)."""
    written = []
    for ext in ("png", "svg"):
        final = os.path.join(out, f"{name}.{ext}")
        tmp = os.path.join(out, f".{name}.tmp.{os.getpid()}.{ext}")
        with plt.rc_context({"svg.hashsalt": "sedpack"}):
            fig.savefig(tmp, dpi=150, bbox_inches="tight", metadata={"Date": None})
        os.replace(tmp, final)
        written.append(final)
    plt.close(fig)
    return written


def curve_label(sweep, eta, extras, mu=None):
    parts = [] if math.isnan(eta) else [f"η = {fmt(eta)} Pa s"]
    if mu is not None:
        parts.append(f"μ = {fmt(mu)}")
    parts += [f"{k} = {v}" for k, v in zip(sweep.extra, extras)]
    return ", ".join(parts)


AXIS_LABELS = {ALPHA: "aspect ratio α = a/b", MU: "friction coefficient μ",
               ETA: "viscosity η (Pa s)"}


def axis_label(key):
    return AXIS_LABELS.get(key, key)


def plot_vs_alpha(sweep, figure, ylabel, mus, title):
    """`figure` against the sweep's x key (alpha unless the sweep does not vary it)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    drawn = 0
    for mu in mus:
        style = mu_style(mu, sweep.mus)
        for (eta, extras), rows in sweep.curves(mu).items():
            pts = [(sweep.xval(sweep.x, r[sweep.x]), number(r[f"{figure}_mean"]),
                    number(r[f"{figure}_sem"])) for r in rows]
            pts = [p for p in pts if not math.isnan(p[1])]
            if not pts:
                continue
            x, y, e = zip(*pts)
            e = [0.0 if math.isnan(v) else v for v in e]
            colour = eta_colour(eta, sweep.etas) if not math.isnan(eta) else f"C{drawn % 10}"
            label = curve_label(sweep, eta, extras, mu if len(mus) > 1 else None)
            ax.errorbar(x, y, yerr=e, color=colour, capsize=3, markersize=6,
                        label=label or None, **style)
            drawn += 1
    ax.set_xlabel(axis_label(sweep.x))
    sweep.label_axis(ax, sweep.x)
    if sweep.x == ETA and len({v for v in sweep.etas if v > 0}) > 1:
        ax.set_xscale("log" if min(sweep.etas) > 0 else "symlog", **(
            {} if min(sweep.etas) > 0 else {"linthresh": min(v for v in sweep.etas if v > 0)}))
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if drawn and any(h.get_label() and not h.get_label().startswith("_")
                     for h in ax.get_legend_handles_labels()[0]):
        ax.legend(fontsize=8)
    return fig, drawn


def plot_any(sweep, x, y, curves, logx=False):
    """`y` (a results_mean figure, e.g. packing_fraction) against the swept key `x`, one curve
    per value of the swept key `curves` (and of every other swept key), error bars the
    standard errors over seeds; `logx`: a logarithmic x axis (for viscosities spanning decades)."""
    for k in [x] + ([curves] if curves else []):
        if k not in sweep.swept or k == SEED:
            raise InputError(f"'{k}' is not a swept key of this sweep (swept: "
                             f"{', '.join(k for k in sweep.swept if k != SEED)})")
    if f"{y}_mean" not in sweep.mean[0]:
        raise InputError(f"'{y}' is not a figure of results_mean.csv ({', '.join(FIGURES)})")
    split = ([curves] if curves else []) + [k for k in sweep.swept
                                            if k not in (x, curves, SEED)]
    groups = {}
    for r in sweep.mean:
        groups.setdefault(tuple(r[k] for k in split), []).append(r)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for n, (values, rows) in enumerate(sorted(groups.items())):
        rows.sort(key=lambda r: sweep.xval(x, r[x]))
        pts = [(sweep.xval(x, r[x]), number(r[f"{y}_mean"]), number(r[f"{y}_sem"])) for r in rows]
        pts = [p for p in pts if not math.isnan(p[1])]
        if not pts:
            continue
        xs, ys, es = zip(*pts)
        es = [0.0 if math.isnan(v) else v for v in es]
        label = ", ".join(f"{k} = {v}" for k, v in zip(split, values))
        ax.errorbar(xs, ys, yerr=es, marker="os^Dv"[n % 5], capsize=3, label=label or None)
    ax.set_xlabel(axis_label(x))
    sweep.label_axis(ax, x)
    if logx:
        ax.set_xscale("log")
    ax.set_ylabel(y.replace("_", " "))
    ax.set_title(f"{y.replace('_', ' ')} against {x}")
    ax.grid(True, alpha=0.3)
    if split:
        ax.legend(fontsize=8)
    name = f"{y}_vs_{x.split('.')[-1]}" + (f"_by_{curves.split('.')[-1]}" if curves else "")
    return fig, name


def plot_chi_vs_phi(sweep):
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    pts = [r for r in sweep.cases
           if not math.isnan(number(r["chi"])) and not math.isnan(number(r["packing_fraction"]))]
    alphas = [number(r[ALPHA]) for r in pts]
    lo, hi = (min(alphas), max(alphas)) if alphas else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.05, hi + 0.05
    for r in pts:
        eta, mu = number(r[ETA]), number(r[MU])
        k = sweep.etas.index(eta) if eta in sweep.etas else 0
        colour = plt.get_cmap("plasma")((number(r[ALPHA]) - lo) / (hi - lo) * 0.9)
        ax.plot(number(r["packing_fraction"]), number(r["chi"]), linestyle="none",
                marker=markers[k % len(markers)], markersize=7, color=colour,
                fillstyle="none" if mu == 0 else "full")
    if pts:
        # Colours use 90 % of the map (its top end is too pale to read): the bar matches that.
        sm = matplotlib.cm.ScalarMappable(
            norm=matplotlib.colors.Normalize(lo, lo + (hi - lo) / 0.9), cmap="plasma")
        fig.colorbar(sm, ax=ax, label="aspect ratio α")
        handles = [Line2D([], [], linestyle="none", color="grey", marker=markers[k % len(markers)],
                          label=f"η = {fmt(eta)} Pa s") for k, eta in enumerate(sweep.etas)]
        for mu in sweep.mus:
            handles.append(Line2D([], [], linestyle="none", color="grey", marker="o",
                                  fillstyle="none" if mu == 0 else "full",
                                  label=f"μ = {fmt(mu)}" + (" (open)" if mu == 0 else "")))
        ax.legend(handles=handles, fontsize=8)
    ax.set_xlabel("packing fraction Φ")
    ax.set_ylabel("orientational order χ")
    ax.set_title("order against looseness, every case (spheres left out)")
    ax.grid(True, alpha=0.3)
    return fig, len(pts)


def main(argv):
    p = argparse.ArgumentParser(prog="plot_sweep.py", add_help=False)
    p.add_argument("out", nargs="?")
    p.add_argument("--x")
    p.add_argument("--y")
    p.add_argument("--curves")
    p.add_argument("--logx", action="store_true")
    p.add_argument("--summaries", action="append", default=[])
    p.add_argument("-h", "--help", action="store_true")
    try:
        args = p.parse_args(argv[1:])
    except SystemExit:
        return 2
    if args.help or args.out is None:
        print(__doc__.strip(), file=sys.stdout if args.help else sys.stderr)
        return 0 if args.help else 2
    out = args.out
    try:
        sweep = Sweep(out, args.summaries)
        if args.y:
            fig, name = plot_any(sweep, args.x or sweep.x, args.y, args.curves, args.logx)
            for w in save(fig, out, name):
                print(f"wrote {w}")
            return 0
    except InputError as e:
        print(f"plot_sweep.py: {e}", file=sys.stderr)
        return 2
    written = []
    against = "aspect ratio" if sweep.x == ALPHA else axis_label(sweep.x).split(" (")[0]
    fig, _ = plot_vs_alpha(sweep, "packing_fraction", "packing fraction Φ", sweep.mus,
                           f"Fig. 2: packing fraction against {against}")
    written += save(fig, out, "fig2_packing_fraction")
    fig, _ = plot_vs_alpha(sweep, "contact_number", "contact number Z (contacts per grain)",
                           sweep.mus, f"Fig. 3: contact number against {against}")
    written += save(fig, out, "fig3_contact_number")
    # Fig. 4a is mu = 0 and 4b mu = 1000 in the paper; otherwise the smallest / largest mu. The
    # file names say which mu they show.
    mus = sweep.mus
    if len(mus) == 1:
        picks = [("b" if mus[0] == 1000 else "a", mus[0])]
    else:
        picks = [("a", 0.0 if 0.0 in mus else mus[0]),
                 ("b", 1000.0 if 1000.0 in mus else mus[-1])]
    panels = [(f"fig4{letter}_chi_mu{fmt(mu)}", mu) for letter, mu in picks]
    for name, mu in panels:
        fig, drawn = plot_vs_alpha(sweep, "chi", "orientational order χ = 1 − 3⟨cos²θ⟩", [mu],
                                   f"Fig. 4{'a' if 'fig4a' in name else 'b'}: χ against "
                                   f"{against}, μ = {fmt(mu)}")
        if drawn:
            written += save(fig, out, name)
        else:
            plt.close(fig)
            print(f"plot_sweep.py: {name}: no non-sphere cases with μ = {fmt(mu)}; not written",
                  file=sys.stderr)
    fig, n = plot_chi_vs_phi(sweep)
    written += save(fig, out, "chi_vs_phi")
    for w in written:
        print(f"wrote {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
