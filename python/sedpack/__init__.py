"""sedpack from Python: configure, run, load, analyse and plot packings and sweeps.

    import sedpack
    cfg = sedpack.Config("examples/demo.toml", set={"particles.count": 100})
    res = sedpack.run(cfg, out="runs/demo100", progress=True)
    print(res.packing_fraction, res.contact_number, res.chi)
    sedpack.analyze(res.path)            # the analysis of `sedpack analyze`, as a dict

The engine, the config parser and the analysis are the C++ ones (the extension `_sedpack`), so a
result from Python is bit for bit what the command line gives, and a bad config is refused with
the command line's message (sedpack.ConfigError). File formats: docs/FORMATS.md; this module:
docs/PYTHON.md.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import _sedpack
from ._sedpack import ConfigError, InputError, SetupError, SimulationError

__version__ = _sedpack.__version__
#: The build of the engine in this module, as summary.json's "build" (docs/FORMATS.md).
build = dict(_sedpack.build)
__all__ = ["Config", "Result", "Contacts", "run", "resume", "load", "analyze", "convert", "sweep",
           "sweep_results", "build", "config_keys", "config_key_docs", "ConfigError", "InputError", "SetupError",
           "SimulationError", "SweepError", "plot"]


class SweepError(RuntimeError):
    """`sedpack sweep` exited with an error (its exit code in .code, docs/SWEEP.md)."""

    def __init__(self, message, code):
        super().__init__(message)
        self.code = code


def config_keys():
    """Every config key, dotted ("fluid.viscosity"), in docs/CONFIG.md's order."""
    return list(_sedpack.config_keys())


def config_key_docs():
    """The key table of docs/CONFIG.md: one dict per key, in config_keys() order, with "key",
    "meaning", "unit", "default", "allowed" and "source" (Markdown text, as `sedpack keys
    --markdown` prints it)."""
    return list(_sedpack.config_key_docs())


# ------------------------------------------------------------------------------------------------
# Config
# ------------------------------------------------------------------------------------------------

def _toml_value(value):
    """A Python value as a TOML literal (what `--set key=VALUE` takes)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if v != v:
            return "nan"
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest text that reads back to the same double
    if isinstance(value, (str, os.PathLike)):
        return json.dumps(os.fspath(value))  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ConfigError(f"a config value must be a number, a bool, a string or a list, got "
                      f"{type(value).__name__} {value!r}")


def _flatten(d, prefix=""):
    """{"fluid": {"viscosity": 1}} and {"fluid.viscosity": 1} alike -> [("fluid.viscosity", 1)]."""
    items = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            items.extend(_flatten(v, key + "."))
        else:
            items.append((key, v))
    return items


def _sets(overrides):
    """A dict of dotted keys or a list of "key=value" strings -> the --set strings."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        return [f"{k}={_toml_value(v)}" for k, v in _flatten(overrides)]
    if isinstance(overrides, str):
        return [overrides]
    return [str(s) for s in overrides]


class Config:
    """A resolved, validated sedpack config (every key: docs/CONFIG.md).

    Config()                             the defaults
    Config("run.toml")                   a TOML file (relative CSV paths: against its folder)
    Config({"fluid": {"viscosity": 0.5}, "particles.count": 200})   a dict (nested or dotted)
    Config(source, set={"run.seed": 2})  then overrides, as `sedpack run --set`

    Refused with sedpack.ConfigError and the command line's message (the key, the range, the
    file and line). A Config is immutable: `cfg.set(key, value)` and `cfg.updated(dict)` return
    new ones. `cfg["fluid.viscosity"]`, `cfg.to_dict()`, `cfg.to_toml()` (exact: it reads back
    to the same config).
    """

    def __init__(self, source=None, set=None):  # noqa: A002 (the CLI's word)
        sets = _sets(set)
        if isinstance(source, Config):
            toml, values = _sedpack.parse(source._toml, "config", "", sets)
        elif source is None:
            toml, values = _sedpack.parse("", "(defaults)", "", sets)
        elif isinstance(source, dict):
            text = "".join(f"{k} = {_toml_value(v)}\n" for k, v in _flatten(source))
            toml, values = _sedpack.parse(text, "config dict", "", sets)
        elif isinstance(source, (str, os.PathLike)):
            path = pathlib.Path(source)
            toml, values = _sedpack.load_file(str(path), sets)
        else:
            raise ConfigError(f"Config(source): a dict, a TOML file's path or None, got "
                              f"{type(source).__name__}")
        self._toml = toml
        self._values = values

    @classmethod
    def from_toml(cls, text, source="config text", base_dir=""):
        """A config from TOML text; `source` names it in messages, relative paths resolve
        against `base_dir` (default: the current folder)."""
        cfg = cls.__new__(cls)
        cfg._toml, cfg._values = _sedpack.parse(text, source, os.fspath(base_dir), [])
        return cfg

    def set(self, key, value):  # noqa: A003
        """A new Config with one key changed (validated as `--set key=value`)."""
        return Config(self, set={key: value})

    def updated(self, overrides):
        """A new Config with every (dotted or nested) key of `overrides` changed."""
        return Config(self, set=overrides)

    def __getitem__(self, key):
        section, _, leaf = key.partition(".")
        try:
            return self._values[section][leaf]
        except KeyError:
            if key in config_keys():  # a key without a value (analysis.slab unset)
                return None
            raise KeyError(f"{key!r} is not a config key (sedpack.config_keys() lists them)") from None

    def to_dict(self):
        """Every key by section, as summary.json's "config" has it."""
        return json.loads(json.dumps(self._values))

    def to_toml(self):
        return self._toml

    def write(self, path):
        """Writes the config as TOML (atomically: a temporary file, then a rename)."""
        path = pathlib.Path(path)
        tmp = path.with_name(f".{path.name}.tmp.{os.getpid()}")
        tmp.write_text(self._toml)
        os.replace(tmp, path)

    def __eq__(self, other):
        return isinstance(other, Config) and self._toml == other._toml

    def __repr__(self):
        p = self._values.get("particles", {})
        f = self._values.get("fluid", {})
        c = self._values.get("contact", {})
        return (f"<sedpack.Config: {p.get('count')} grains, alpha = {p.get('aspect_ratio')}, "
                f"mu = {c.get('friction')}, eta = {f.get('viscosity')} Pa s>")


def _as_config(config):
    return config if isinstance(config, Config) else Config(config)


# ------------------------------------------------------------------------------------------------
# Reading a run folder
# ------------------------------------------------------------------------------------------------

def _read_csv(path):
    """A CSV with a header as a numpy structured array (names exactly as in the header; empty
    fields of float columns are NaN)."""
    arr = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8",
                        deletechars="", replace_space=" ", autostrip=True, ndmin=1)
    return arr


def _column(arr, name, dtype=float):
    return np.asarray(arr[name], dtype=dtype)


class Contacts:
    """The contact network of a run (contacts.csv, docs/FORMATS.md): one entry per contact.

    i, j: grain ids (j = -1: the floor); points (M, 3) [m]; normals (M, 3), unit, from i to j;
    overlaps (M,) [m]; fn, ft (M,) [N] (ft NaN where unknown)."""

    def __init__(self, arr):
        n = 0 if arr is None else arr.shape[0]
        if n == 0:
            self.i = self.j = np.zeros(0, dtype=np.int64)
            self.points = self.normals = np.zeros((0, 3))
            self.overlaps = self.fn = self.ft = np.zeros(0)
            return
        self.i = _column(arr, "i", np.int64)
        self.j = _column(arr, "j", np.int64)
        self.points = np.column_stack([_column(arr, c) for c in ("xc", "yc", "zc")])
        self.normals = np.column_stack([_column(arr, c) for c in ("nx", "ny", "nz")])
        self.overlaps = _column(arr, "overlap")
        self.fn = _column(arr, "fn")
        self.ft = _column(arr, "ft")

    def __len__(self):
        return len(self.i)


def _rotate_z(q):
    """The body z axis (a spheroid's symmetry axis) in the lab frame, for quaternions (w,x,y,z)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


class Result:
    """A run folder, loaded (sedpack.load or sedpack.run). Arrays are numpy, SI units:

    ids (N,), positions (N, 3), quaternions (N, 4) as (w, x, y, z) body -> lab, semi_axes (N, 3)
    along body x, y, z: (a, a, b) for a spheroid, b along its symmetry axis, and (a, c, b) for a
    triaxial grain (particles.csv's column c), axes (N, 3) the body z axis in the lab frame,
    velocities (N, 3), angular_velocities (N, 3) (lab frame), fixed (N,) bool; contacts
    (Contacts); summary (dict, summary.json), series and profile (structured arrays with the
    columns of series.csv and profile.csv); config (Config). Shortcuts: packing_fraction,
    contact_number, chi, s2, settled.
    """

    def __init__(self, path):
        self.path = pathlib.Path(path)
        d = self.path
        if not (d / "particles.csv").is_file():
            raise InputError(f"{d}: no particles.csv (is this a finished sedpack run folder?)")
        self.config = Config(d / "config.toml") if (d / "config.toml").is_file() else None
        self.summary = json.loads((d / "summary.json").read_text()) \
            if (d / "summary.json").is_file() else {}
        p = _read_csv(d / "particles.csv")
        self.ids = _column(p, "id", np.int64)
        self.positions = np.column_stack([_column(p, c) for c in ("x", "y", "z")])
        self.quaternions = np.column_stack([_column(p, c) for c in ("qw", "qx", "qy", "qz")])
        self.velocities = np.column_stack([_column(p, c) for c in ("vx", "vy", "vz")])
        self.angular_velocities = np.column_stack([_column(p, c) for c in ("wx", "wy", "wz")])
        a, b = _column(p, "a"), _column(p, "b")
        # Column c (body y) is there when some grain is triaxial; a spheroid's c is its a.
        c = _column(p, "c") if "c" in p.dtype.names else a
        self.semi_axes = np.column_stack([a, c, b])
        self.fixed = _column(p, "fixed", np.int64) == 1
        self.axes = _rotate_z(self.quaternions)
        c = d / "contacts.csv"
        self.contacts = Contacts(_read_csv(c) if c.is_file() and c.stat().st_size > 0 and
                                 len(c.read_text().splitlines()) > 1 else None)
        self.series = _read_csv(d / "series.csv") if (d / "series.csv").is_file() else None
        self.profile = _read_csv(d / "profile.csv") if (d / "profile.csv").is_file() else None

    def __len__(self):
        return len(self.ids)

    @property
    def packing_fraction(self):
        return self.summary.get("packing_fraction")

    @property
    def contact_number(self):
        return self.summary.get("contact_number")

    @property
    def chi(self):
        return self.summary.get("chi")

    @property
    def s2(self):
        return self.summary.get("s2")

    @property
    def settled(self):
        return self.summary.get("settled")

    def __repr__(self):
        def f(v):
            return "-" if v is None else f"{v:.4f}"
        return (f"<sedpack.Result {self.path}: {len(self)} grains, Phi = "
                f"{f(self.packing_fraction)}, Z = {f(self.contact_number)}, chi = {f(self.chi)}>")


def load(run_dir):
    """The outputs of a finished run folder as a Result."""
    return Result(run_dir)


# ------------------------------------------------------------------------------------------------
# Running
# ------------------------------------------------------------------------------------------------

class _Printer:
    """progress=True: a line on stderr at most every second (rewritten in place on a terminal,
    one per line otherwise, e.g. in a log or a notebook)."""

    def __init__(self):
        self.last = 0.0
        self.tty = sys.stderr.isatty()

    def __call__(self, p):
        now = time.monotonic()
        if now - self.last < 1.0:
            return
        self.last = now
        line = (f"t = {p['time']:.4f} s | {p['stage']} | settled {p['settled']}/{p['mobile']} | "
                f"{p['wall_seconds']:.0f} s wall")
        if self.tty:
            print("\r" + line, end="", file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)


def _progress(progress):
    if progress is True:
        return _Printer()
    if progress in (None, False):
        return None
    if not callable(progress):
        raise TypeError("progress must be a callable(dict), True or None")
    return progress


def run(config, out=None, progress=None, log=None):
    """Runs one simulation in this process and returns its Result.

    config: a Config, a dict or a TOML file's path. out: the run folder (default: a new
    temporary folder, kept). progress: None, True (a line on stderr) or a callable that gets, at
    every series.csv row, a dict with time, steps, settled, mobile, kinetic_energy, max_speed,
    contacts, stage and wall_seconds; an exception it raises stops the run (checkpoint written)
    and is raised again. log: a callable(str) for the run's messages (default: stderr). Ctrl-C
    writes the checkpoint and raises KeyboardInterrupt; `sedpack.resume(out)` continues.
    Raises ConfigError, SetupError or SimulationError with the command line's messages.
    """
    cfg = _as_config(config)
    if out is None:
        out = tempfile.mkdtemp(prefix="sedpack-run-")
    out = os.fspath(out)
    _sedpack.run(cfg.to_toml(), out, progress is None or progress is False, _progress(progress),
                 log)
    if progress is True and sys.stderr.isatty():
        print(file=sys.stderr)  # end the line rewritten in place
    return load(out)


def resume(run_dir, set=None, progress=None, log=None):  # noqa: A002
    """Continues the run in `run_dir` from its checkpoint (as `sedpack run --resume`); `set`
    may change run.* and output.* keys (e.g. {"run.max_time": 10})."""
    d = os.fspath(run_dir)
    _sedpack.resume(d, _sets(set), progress is None or progress is False, _progress(progress),
                    log)
    return load(d)


# ------------------------------------------------------------------------------------------------
# Analysis
# ------------------------------------------------------------------------------------------------

_CSV_COLUMNS = ["id", "x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "wx", "wy", "wz",
                "a", "b", "fixed"]


def _state_csv(positions, quaternions, semi_axes, fixed=None, ids=None):
    """particles.csv text of arrays (every double in its shortest exact form)."""
    x = np.asarray(positions, dtype=float).reshape(-1, 3)
    n = x.shape[0]
    q = np.asarray(quaternions, dtype=float).reshape(n, 4)
    s = np.asarray(semi_axes, dtype=float)
    if s.ndim == 2 and s.shape[1] == 3:
        a, c, b = s[:, 0], s[:, 1], s[:, 2]
    elif s.ndim == 2 and s.shape[1] == 2:
        a, b = s[:, 0], s[:, 1]
        c = a
    else:
        raise InputError("semi_axes must be (N, 3) as (a, c, b) along body x, y, z or (N, 2) as "
                         "(a, b) for spheroids")
    triaxial = bool(np.any(c != a))
    f = np.zeros(n, dtype=int) if fixed is None else np.asarray(fixed).astype(int).reshape(n)
    i = np.arange(n) if ids is None else np.asarray(ids, dtype=np.int64).reshape(n)
    columns = list(_CSV_COLUMNS)
    if triaxial:  # column c after b (docs/FORMATS.md)
        columns.insert(columns.index("b") + 1, "c")
    lines = [",".join(columns)]
    for k in range(n):
        axes = [a[k], b[k], c[k]] if triaxial else [a[k], b[k]]
        row = [str(int(i[k]))] + [repr(float(v)) for v in (*x[k], *q[k])] + ["0"] * 6 + \
              [repr(float(v)) for v in axes] + [str(int(f[k]))]
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def analyze(source=None, config=None, set=None, *, positions=None, quaternions=None,  # noqa: A002
            semi_axes=None, fixed=None, ids=None):
    """The analysis of `sedpack analyze` (docs/ANALYSIS.md) as a dict: packing_fraction,
    contact_number, contact_number_no_rattlers, chi, s2, qzz, director, slab, bed_bottom,
    bed_top, n_particles, n_in_slab, histograms.

    source: a run folder, a particles.csv path or a Result; or leave it out and give arrays
    (positions (N, 3), quaternions (N, 4) as w, x, y, z, semi_axes (N, 3) as (a, c, b) along body
    x, y, z or (N, 2) as a spheroid's (a, b), fixed (N,)).
    config: the state's config (default: config.toml beside the CSV; needed for arrays, for the
    box width and the analysis keys); set: overrides, e.g. {"analysis.slab": [0.01, 0.03]}.
    """
    if source is not None:
        if isinstance(source, Result):
            source = source.path
        path = pathlib.Path(source)
        csv = path / "particles.csv" if path.is_dir() else path
        if not csv.is_file():
            raise InputError(f"{csv}: cannot open (no such file)")
        if config is None:
            beside = csv.parent / "config.toml"
            if not beside.is_file():
                raise ConfigError(f"no config given and no config.toml beside {csv}: the "
                                  f"state's box width is needed")
            config = beside
        text, name = csv.read_text(), str(csv)
    else:
        if positions is None or quaternions is None or semi_axes is None:
            raise InputError("analyze: give a run folder, a particles.csv or the arrays "
                             "positions, quaternions and semi_axes")
        if config is None:
            raise ConfigError("analyze(arrays): give the state's config (its box width and "
                              "analysis keys)")
        text, name = _state_csv(positions, quaternions, semi_axes, fixed, ids), "(arrays)"
    cfg = Config(_as_config(config), set=set)
    return _sedpack.analyze(text, name, cfg.to_toml())


# ------------------------------------------------------------------------------------------------
# Sweeps
# ------------------------------------------------------------------------------------------------

def _binary():
    """The sedpack executable a sweep runs: $SEDPACK_BINARY, the one installed with this package
    (PREFIX/bin/sedpack), the build tree's, the configured install location, or PATH."""
    env = os.environ.get("SEDPACK_BINARY")
    candidates = [env] if env else []
    here = pathlib.Path(__file__).resolve()
    # Installed (PREFIX/lib/python3.X/dist-packages/sedpack): the binary of the same install.
    if any(part.endswith("-packages") for part in here.parts) and len(here.parents) > 4:
        candidates.append(str(here.parents[4] / "bin" / "sedpack"))
    candidates += [_sedpack.build_binary, _sedpack.install_binary]
    for c in candidates:
        if c and os.access(c, os.X_OK):
            return c
    found = shutil.which("sedpack")
    if found:
        return found
    raise FileNotFoundError("no sedpack executable found (set SEDPACK_BINARY)")


def _sweep_out(sweep_file):
    import tomllib
    with open(sweep_file, "rb") as f:
        doc = tomllib.load(f)
    return doc.get("out", pathlib.Path(sweep_file).stem)


def sweep(sweep_file, out=None, jobs=None, shard=None, collect=False, quiet=True):
    """Runs `sedpack sweep` (docs/SWEEP.md) and returns its results table (sweep_results).

    Resumable like the command: calling it again continues an interrupted sweep. shard: (i, n)
    runs only the cases with index % n == i (no tables: returns None). A case that fails, or a
    bad sweep file, raises SweepError with the command's message; Ctrl-C stops the running
    cases at their checkpoints and raises KeyboardInterrupt.
    """
    cmd = [_binary(), "sweep", os.fspath(sweep_file)]
    if out is not None:
        cmd += ["--out", os.fspath(out)]
    if jobs is not None:
        cmd += ["--jobs", str(int(jobs))]
    if shard is not None:
        cmd += ["--shard", f"{int(shard[0])}/{int(shard[1])}"]
    if collect:
        cmd.append("--collect")
    if quiet:
        cmd.append("--quiet")
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    try:
        _, err = proc.communicate()
    except KeyboardInterrupt:
        proc.send_signal(2)  # SIGINT: the cases write checkpoints
        proc.wait()
        raise
    if err and not quiet:
        sys.stderr.write(err)
    if proc.returncode not in (0, 4):
        raise SweepError(f"sedpack sweep exited {proc.returncode}: {err.strip()[-2000:]}",
                         proc.returncode)
    if shard is not None:
        return None
    folder = out if out is not None else _sweep_out(sweep_file)
    return sweep_results(folder)


def convert(source, dest, config=None):
    """`sedpack convert`: a grain state between particles.csv and a LAMMPS data file
    (atom_style ellipsoid; docs/FORMATS.md, "LAMMPS data files"), the format of each from its
    extension (.data, .lmp, .lammps: LAMMPS). source: a file, a run folder or a Result (its
    particles.csv); config: for a CSV, the state's config (default: config.toml beside it).
    A LAMMPS file starts a run as `particles.initial`."""
    if isinstance(source, Result):
        source = source.path
    source = pathlib.Path(source)
    if source.is_dir():
        source = source / "particles.csv"
    cmd = [_binary(), "convert", os.fspath(source), os.fspath(dest), "--quiet"]
    if config is not None:
        if isinstance(config, Config):
            tmp = pathlib.Path(tempfile.mkdtemp(prefix="sedpack-convert-")) / "config.toml"
            config.write(tmp)
            config = tmp
        cmd += ["--config", os.fspath(config)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        message = proc.stderr.strip().removeprefix("error: ")
        raise (InputError if proc.returncode == 2 else RuntimeError)(message)
    return pathlib.Path(dest)


def sweep_results(folder, mean=False, pandas=False):
    """A sweep's results.csv (or, mean=True, results_mean.csv) as a numpy structured array with
    the file's column names (swept keys such as "particles.aspect_ratio", then
    packing_fraction, contact_number, ..., case; docs/SWEEP.md); pandas=True gives a
    pandas.DataFrame instead (where pandas is installed)."""
    path = pathlib.Path(folder) / ("results_mean.csv" if mean else "results.csv")
    if not path.is_file():
        raise InputError(f"{path}: no such file (has the sweep been collected?)")
    if pandas:
        import pandas as pd  # only where installed
        return pd.read_csv(path)
    return _read_csv(path)


from . import plot  # noqa: E402  (matplotlib is imported only when a plot is drawn)
