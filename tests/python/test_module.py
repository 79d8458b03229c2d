"""The Python module against the command line it wraps (ctest label `python`; run by the README's
test command). Every check compares with what the `sedpack` binary itself writes or says, or with
an exact expectation: the module must add no physics and lose no bit.

Run by hand: PYTHONPATH=build/python SEDPACK_BINARY=build/bin/sedpack /usr/bin/python3 -m pytest
tests/python
"""

import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import sedpack

BINARY = os.environ.get("SEDPACK_BINARY", sedpack._sedpack.build_binary)

# 25 grains on a base layer in a 15 mm box, 40000 steps (0.1 s: the first grains have landed):
# about half a second.
TINY = """\
[domain]
width = 0.015
height = 0.024
[particles]
count = 25
equivalent_radius = 0.002
aspect_ratio = 0.6
[run]
max_steps = 40000
threads = 1
[output]
frame_interval = 0.0
"""


def cli(*args, cwd=None):
    return subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def test_a_bad_config_is_refused_with_the_command_lines_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[fluid]\nviscocity = 0.5\n")
    r = cli("run", bad, "--out", tmp_path / "never")
    assert r.returncode == 2
    with pytest.raises(sedpack.ConfigError) as e:
        sedpack.Config(bad)
    assert r.stderr.strip() == f"error: {e.value}"
    assert "did you mean 'fluid.viscosity'" in str(e.value)
    # A dict names the key and the range, as a file does; ConfigError is a ValueError.
    with pytest.raises(ValueError, match=r"contact.restitution = 1.5 is out of range"):
        sedpack.Config({"contact": {"restitution": 1.5}})
    with pytest.raises(sedpack.ConfigError, match="run.time_step = 0 is not a time step"):
        sedpack.Config(set={"run.time_step": 0})


def test_config_round_trips_and_is_immutable(tiny):
    cfg = sedpack.Config(tiny)
    assert sedpack.Config.from_toml(cfg.to_toml()) == cfg
    assert sedpack.Config(cfg.to_dict()) == cfg  # the dict of every key reads back the same
    other = cfg.set("fluid.viscosity", 0.25)
    assert other["fluid.viscosity"] == 0.25 and cfg["fluid.viscosity"] == 0.1
    assert other != cfg
    assert sedpack.Config({"fluid.viscosity": 0.25, "particles": {"count": 25}})[
        "particles.count"] == 25
    assert "fluid.viscosity" in sedpack.config_keys()
    with pytest.raises(KeyError):
        cfg["fluid.viscocity"]


def test_run_in_process_equals_the_command_line_bit_for_bit(tiny, tmp_path):
    assert cli("run", tiny, "--out", tmp_path / "cli", "-q").returncode == 0
    rows = []
    res = sedpack.run(sedpack.Config(tiny), out=tmp_path / "py", progress=rows.append)
    for f in ("particles.csv", "contacts.csv", "series.csv", "profile.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for k in ("packing_fraction", "contact_number", "chi", "s2", "steps", "sim_time"):
        assert res.summary[k] == cli_summary[k], k
    # The module's engine is the command line's build, and each summary names it.
    assert res.summary["build"] == cli_summary["build"] == sedpack.build
    assert set(sedpack.build) == {"version", "commit", "dirty", "compiler", "build_type", "flags"}
    assert sedpack.build["version"] == sedpack.__version__
    # One progress call per series.csv row after the first (which is written before any step).
    assert len(rows) == len(res.series) - 1
    assert rows[-1]["mobile"] == 25 and rows[-1]["steps"] <= 40000
    assert [r["time"] for r in rows] == res.series["t"][1:].tolist()


def test_load_gives_the_files_arrays_exactly(tiny, tmp_path):
    assert cli("run", tiny, "--out", tmp_path / "r", "-q").returncode == 0
    res = sedpack.load(tmp_path / "r")
    text = (tmp_path / "r" / "particles.csv").read_text().splitlines()
    header = text[0].split(",")
    rows = [line.split(",") for line in text[1:]]
    assert len(res) == len(rows)
    col = {name: k for k, name in enumerate(header)}
    for n, row in enumerate(rows):
        assert res.ids[n] == int(row[col["id"]])
        assert res.positions[n].tolist() == [float(row[col[c]]) for c in "xyz"]
        assert res.quaternions[n].tolist() == [float(row[col[c]]) for c in ("qw", "qx", "qy",
                                                                            "qz")]
        assert res.semi_axes[n].tolist() == [float(row[col["a"]])] * 2 + [float(row[col["b"]])]
        assert bool(res.fixed[n]) == (row[col["fixed"]] == "1")
    # The symmetry axis is the body z axis rotated to the lab frame: a unit vector.
    assert np.allclose(np.linalg.norm(res.axes, axis=1), 1.0, atol=1e-12)
    # cos(theta) of the axes equals the VTK/XYZ column the run wrote (packing.xyz, last column).
    xyz = (tmp_path / "r" / "packing.xyz").read_text().splitlines()[2:]
    cos_written = np.array([float(line.split()[-1]) for line in xyz])
    assert np.allclose(np.abs(res.axes[:, 2]), cos_written, atol=1e-12)
    contacts = (tmp_path / "r" / "contacts.csv").read_text().splitlines()
    assert len(res.contacts) == len(contacts) - 1 > 0
    assert np.allclose(np.linalg.norm(res.contacts.normals, axis=1), 1.0, atol=1e-12)
    # i and j are grain ids (j = -1 would be the floor, which only fixed grains touch here).
    assert set(res.contacts.i.tolist()) | set(res.contacts.j.tolist()) <= set(res.ids.tolist())
    assert res.packing_fraction == json.loads((tmp_path / "r" / "summary.json").read_text())[
        "packing_fraction"]


def test_analyze_reproduces_the_runs_summary_from_a_folder_and_from_arrays(tiny, tmp_path):
    res = sedpack.run(tiny, out=tmp_path / "r")
    for a in (sedpack.analyze(res.path),
              sedpack.analyze(res.path / "particles.csv"),
              sedpack.analyze(positions=res.positions, quaternions=res.quaternions,
                              semi_axes=res.semi_axes, fixed=res.fixed, ids=res.ids,
                              config=res.config)):
        for k in ("packing_fraction", "contact_number", "contact_number_no_rattlers", "chi",
                  "s2", "qzz", "slab", "bed_bottom", "bed_top", "n_in_slab", "structure"):
            assert a[k] == res.summary[k], k
    # And `sedpack analyze` of the same folder with another slab agrees with analyze(set=...).
    r = cli("analyze", res.path / "particles.csv", "--out", tmp_path / "an", "-q", "--set",
            "analysis.slab=[0.004, 0.012]")
    assert r.returncode == 0, r.stderr
    cli_an = json.loads((tmp_path / "an" / "summary.json").read_text())
    py_an = sedpack.analyze(res.path, set={"analysis.slab": [0.004, 0.012]})
    assert py_an["packing_fraction"] == cli_an["packing_fraction"]
    assert py_an["slab"] == [0.004, 0.012]


def test_triaxial_grains_load_with_their_three_semi_axes_and_analyze_from_arrays(tiny, tmp_path):
    # A short triaxial run (particles.shape = "ellipsoid"): semi_axes holds (a, c, b) from the
    # columns a, c, b of particles.csv, and analyze() of those arrays writes column c, so it
    # reproduces the run's summary, per-axis order included.
    sets = {"particles.shape": "ellipsoid", "particles.axis_ratios": [0.8, 1.0, 1.25]}
    res = sedpack.run(sedpack.Config(tiny, set=sets), out=tmp_path / "t")
    text = (tmp_path / "t" / "particles.csv").read_text().splitlines()
    header = text[0].split(",")
    assert header[14:18] == ["a", "b", "c", "fixed"]
    first = text[1].split(",")
    assert res.semi_axes[0].tolist() == [float(first[14]), float(first[16]), float(first[15])]
    assert np.all(res.semi_axes[:, 0] < res.semi_axes[:, 1])  # 0.8 : 1 along x : y
    a = sedpack.analyze(positions=res.positions, quaternions=res.quaternions,
                        semi_axes=res.semi_axes, fixed=res.fixed, ids=res.ids, config=res.config)
    for k in ("packing_fraction", "contact_number", "chi", "s2", "body_axes"):
        assert a[k] == res.summary[k], k


def test_a_bad_state_is_refused_naming_the_row(tiny, tmp_path):
    res = sedpack.run(tiny, out=tmp_path / "r")
    q = res.quaternions.copy()
    q[3] *= 2.0
    with pytest.raises(sedpack.InputError, match=r"\(arrays\):5: column 'qw'"):
        sedpack.analyze(positions=res.positions, quaternions=q, semi_axes=res.semi_axes,
                        config=res.config)


def test_an_exception_in_progress_stops_at_a_checkpoint_and_resume_finishes_bitwise(tiny,
                                                                                    tmp_path):
    sedpack.run(tiny, out=tmp_path / "whole")

    class Stop(Exception):
        pass

    def stop_at_half(p):
        if p["steps"] >= 20000:
            raise Stop()

    with pytest.raises(Stop):
        sedpack.run(tiny, out=tmp_path / "split", progress=stop_at_half)
    assert (tmp_path / "split" / "checkpoint.bin").is_file()
    assert not (tmp_path / "split" / "summary.json").exists()
    res = sedpack.resume(tmp_path / "split")
    assert res.summary["steps"] == 40000
    for f in ("particles.csv", "series.csv"):
        assert (tmp_path / "split" / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f


def test_a_failed_simulation_raises_simulation_error(tiny, tmp_path):
    # A time step 300 times too long: the grains fly apart; the message names grain and step.
    with pytest.raises(sedpack.SimulationError, match=r"grain id \d+ .* at step \d+"):
        sedpack.run(sedpack.Config(tiny, set={"run.time_step": 1e-3, "run.max_steps": 100000}),
                    out=tmp_path / "r")


def test_sweep_and_sweep_results(tmp_path):
    (tmp_path / "base.toml").write_text(TINY.replace("max_steps = 40000", "max_steps = 600"))
    (tmp_path / "s.toml").write_text(
        'base = "base.toml"\n[grid]\n"particles.aspect_ratio" = [0.6, 1.0]\n'
        '"run.seed" = [1, 2]\n')
    table = sedpack.sweep(tmp_path / "s.toml", out=tmp_path / "out", jobs=2)
    assert table.shape == (4,)
    assert table.dtype.names[:2] == ("particles.aspect_ratio", "run.seed")
    for row in table:
        s = json.loads((tmp_path / "out" / row["case"] / "summary.json").read_text())
        assert row["packing_fraction"] == s["packing_fraction"]
        assert row["contact_number"] == s["contact_number"]
        assert (math.isnan(row["chi"]) if s["chi"] is None else row["chi"] == s["chi"])
    mean = sedpack.sweep_results(tmp_path / "out", mean=True)
    assert mean["n_seeds"].tolist() == [2, 2]
    phi = table["packing_fraction"]
    assert mean["packing_fraction_mean"][0] == pytest.approx(phi[:2].mean(), rel=1e-15)
    # A failing sweep raises with the command's message and exit code.
    (tmp_path / "bad.toml").write_text('base = "base.toml"\n[grid]\n"run.sed" = [1]\n')
    with pytest.raises(sedpack.SweepError) as e:
        sedpack.sweep(tmp_path / "bad.toml", out=tmp_path / "bad")
    assert e.value.code == 2 and "run.sed" in str(e.value)


def test_plots_draw_what_they_say(tiny, tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    res = sedpack.run(tiny, out=tmp_path / "r")
    ax = sedpack.plot.profile(res)
    assert ax.get_ylabel() == "height z (mm)"
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == r"$\Phi(z)$"]
    assert line.get_xdata().tolist() == res.profile["phi"].tolist()
    ax = sedpack.plot.orientation(res)
    heights = [p.get_height() for p in ax.patches]
    assert sum(heights) * (1.0 / len(heights)) == pytest.approx(1.0)  # a density
    table = np.array([(0.6, 1, 0.55), (1.0, 1, 0.60), (0.6, 2, 0.57), (1.0, 2, 0.62)],
                     dtype=[("particles.aspect_ratio", float), ("run.seed", int),
                            ("packing_fraction", float)])
    ax = sedpack.plot.sweep(table, "particles.aspect_ratio", "packing_fraction",
                            curves="run.seed")
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["run.seed = 1",
                                                                  "run.seed = 2"]
    assert ax.get_xlabel() == "particles.aspect_ratio"
    plt.close("all")


EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"


def test_the_examples_run(tmp_path):
    env = dict(os.environ)
    r = subprocess.run(["/usr/bin/python3", EXAMPLES / "run_packing.py", "--out", tmp_path / "p",
                        "--set", "run.max_steps=3000"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p" / "packing.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((tmp_path / "p" / "summary.json").read_text())["steps"] == 3000
    quick = pathlib.Path(__file__).resolve().parents[2] / "docs" / "figures" / "quick"
    (tmp_path / "q").mkdir()
    for f in ("results.csv", "results_mean.csv"):
        (tmp_path / "q" / f).write_bytes((quick / f).read_bytes())
    r = subprocess.run(["/usr/bin/python3", EXAMPLES / "read_sweep.py", tmp_path / "q"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "swept: particles.aspect_ratio, contact.friction, fluid.viscosity" in r.stdout
    assert (tmp_path / "q" / "phi_vs_alpha.png").is_file()


def test_convert_to_lammps_and_start_a_run_from_it(tiny, tmp_path):
    res = sedpack.run(tiny, out=tmp_path / "r")
    data = sedpack.convert(res, tmp_path / "state.data")
    assert "Atoms # ellipsoid" in data.read_text()
    back = sedpack.convert(data, tmp_path / "back.csv")
    b = sedpack.load(tmp_path / "r")  # the run's own arrays, to compare with the round trip
    text = back.read_text().splitlines()
    assert text[0] == (tmp_path / "r" / "particles.csv").read_text().splitlines()[0]
    xs = np.array([[float(v) for v in line.split(",")[1:4]] for line in text[1:]])
    assert xs.tolist() == b.positions.tolist()
    cfg = sedpack.Config(res.config, set={"particles.initial": str(data), "run.max_steps": 300})
    again = sedpack.run(cfg, out=tmp_path / "again")
    assert len(again) == len(res)
    with pytest.raises(sedpack.InputError, match="cannot open|does not exist|No such"):
        sedpack.convert(tmp_path / "nothere.data", tmp_path / "x.csv")


def _plot_sweep_module():
    import importlib.util
    path = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "plot_sweep.py"
    spec = importlib.util.spec_from_file_location("plot_sweep", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_plot_sweep_puts_the_swept_key_on_the_x_axis_and_names_files_by_what_they_show(tmp_path):
    """An eta sweep at one alpha and mu = 0.5: Figures 2-4 against eta, fig4 named mu0.5; --y
    draws any figure against any swept key, one curve per value of another."""
    (tmp_path / "results_mean.csv").write_text(
        "fluid.viscosity,contact.friction,n_seeds,packing_fraction_mean,packing_fraction_sem,"
        "contact_number_mean,contact_number_sem,chi_mean,chi_sem\n"
        "0.1,0.5,1,0.58,,4.1,,0.1,\n1,0.5,1,0.57,,4.0,,0.12,\n"
        "0.1,1000,1,0.55,,3.9,,0.05,\n1,1000,1,0.54,,3.8,,0.06,\n")
    (tmp_path / "results.csv").write_text(
        "fluid.viscosity,contact.friction,packing_fraction,chi,case\n"
        "0.1,0.5,0.58,0.1,a\n1,0.5,0.57,0.12,b\n0.1,1000,0.55,0.05,c\n1,1000,0.54,0.06,d\n")
    mod = _plot_sweep_module()
    sweep = mod.Sweep(str(tmp_path))
    assert sweep.x == "fluid.viscosity"
    fig, drawn = mod.plot_vs_alpha(sweep, "packing_fraction", "Phi", sweep.mus, "t")
    assert drawn == 2 and fig.axes[0].get_xlabel() == "viscosity η (Pa s)"
    r = subprocess.run(["/usr/bin/python3", mod.__file__, str(tmp_path)], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig4a_chi_mu0.5.png").is_file()  # not "mu0": the mu it shows
    assert (tmp_path / "fig4b_chi_mu1000.png").is_file()
    r = subprocess.run(["/usr/bin/python3", mod.__file__, str(tmp_path), "--y", "chi", "--x",
                        "contact.friction", "--curves", "fluid.viscosity"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "chi_vs_friction_by_viscosity.png").is_file()
    fig, name = mod.plot_any(sweep, "contact.friction", "chi", "fluid.viscosity")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["fluid.viscosity = 0.1", "fluid.viscosity = 1"]
    r = subprocess.run(["/usr/bin/python3", mod.__file__, str(tmp_path), "--y", "chi", "--x",
                        "run.seed"], capture_output=True, text=True)
    assert r.returncode == 2 and "not a swept key" in r.stderr


def test_plot_sweep_places_list_values_by_category(tmp_path):
    """A sweep over particles.axis_ratios (values that are lists): each value at its own place
    on the x axis, in the table's order, labelled by the value."""
    (tmp_path / "results_mean.csv").write_text(
        "particles.axis_ratios,contact.friction,n_seeds,packing_fraction_mean,"
        "packing_fraction_sem,contact_number_mean,contact_number_sem,chi_mean,chi_sem\n"
        "\"[0.8, 1, 1.25]\",0,2,0.73,0.004,10.5,0.1,0.3,0.02\n"
        "\"[0.6, 1, 1.5]\",0,2,0.71,0.005,10.1,0.1,0.4,0.02\n")
    (tmp_path / "results.csv").write_text(
        "particles.axis_ratios,contact.friction,packing_fraction,chi,case\n"
        "\"[0.8, 1, 1.25]\",0,0.73,0.3,a\n\"[0.6, 1, 1.5]\",0,0.71,0.4,b\n")
    mod = _plot_sweep_module()
    sweep = mod.Sweep(str(tmp_path))
    assert sweep.x == "particles.axis_ratios"
    fig, drawn = mod.plot_vs_alpha(sweep, "packing_fraction", "Phi", sweep.mus, "t")
    ax = fig.axes[0]
    assert drawn == 1
    assert ax.lines[0].get_xdata().tolist() == [0.0, 1.0]
    assert ax.lines[0].get_ydata().tolist() == [0.73, 0.71]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["[0.8, 1, 1.25]", "[0.6, 1, 1.5]"]
    r = subprocess.run(["/usr/bin/python3", mod.__file__, str(tmp_path)], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig2_packing_fraction.png").is_file()


def test_key_table_is_the_cli_key_table():
    """sedpack.config_key_docs() is the table `sedpack keys --markdown` prints (docs/CONFIG.md),
    and each row's default is the default Config's value."""
    docs = sedpack.config_key_docs()
    assert [d["key"] for d in docs] == sedpack.config_keys()
    out = subprocess.run([BINARY, "keys", "--markdown"], check=True, capture_output=True,
                         text=True).stdout.splitlines()[2:]
    for d, line in zip(docs, out, strict=True):
        assert line == (f"| `{d['key']}` | {d['meaning']} | {d['unit']} | {d['default']} | "
                        f"{d['allowed']} | {d['source']} |")
    rows = {d["key"]: d for d in docs}
    assert rows["fluid.viscosity"]["unit"] == "Pa s"
    assert float(rows["fluid.viscosity"]["default"]) == sedpack.Config()["fluid.viscosity"]


def test_plot_stokes_number_speeds_and_table(tmp_path):
    """scripts/plot_stokes_number.py: the Schiller-Naumann terminal speed tends to Stokes's
    (rho_p - rho_f) g d^2 / (18 eta) at small Re and satisfies the balance at Re ~ 13; the Stokes
    numbers of the paper's grains at eta = 0.5, 1, 2 Pa s are 0.07, 0.017, 0.004 (the Phi_SLP
    study's estimate); the table averages seeds with the standard error."""
    import importlib.util
    path = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "plot_stokes_number.py"
    spec = importlib.util.spec_from_file_location("plot_stokes_number", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    d = 4e-3
    stokes = lambda eta: 1700.0 * 9.81 * d * d / (18.0 * eta)  # noqa: E731
    assert mod.terminal_speed(2700.0, 1000.0, 50.0, 9.81, d) == pytest.approx(stokes(50.0), rel=3e-4)
    # At Re ~ 13 the speed is Stokes's divided by the Schiller-Naumann factor at that Re.
    v = mod.terminal_speed(2700.0, 1000.0, 0.05, 9.81, d)
    re = 1000.0 * v * d / 0.05
    assert 10.0 < re < 20.0
    assert v * (1.0 + 0.15 * re**0.687) == pytest.approx(stokes(0.05), rel=1e-9)
    cfg = lambda eta: {"particles": {"equivalent_radius": 2e-3, "density": 2700.0},  # noqa: E731
                       "fluid": {"density": 1000.0, "viscosity": eta, "gravity": 9.81}}
    assert [round(mod.stokes_number(cfg(e)), 3) for e in (0.5, 1.0, 2.0)] == [0.068, 0.017, 0.004]
    (tmp_path / "results.csv").write_text(
        "particles.aspect_ratio,contact.friction,fluid.viscosity,run.seed,packing_fraction,"
        "contact_number,chi\n1,1000,1,1,0.55,4.2,\n1,1000,1,2,0.56,4.3,\n1,0,1,1,0.64,6.0,\n")
    out = tmp_path / "st.png"
    r = subprocess.run(["/usr/bin/python3", str(path), str(out), "--bed", "x",
                        str(tmp_path / "results.csv")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.is_file()
    assert "| x | 1 | 1 | 0.0174 | 2 | 0.5550 ± 0.0050 | 4.25 ± 0.05 | – |" in r.stdout
