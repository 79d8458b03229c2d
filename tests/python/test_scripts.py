"""The study scripts of scripts/ and the build's cmake/build_info.cmake against exact expectations.

scripts/slp_table.py turns the sweeps' results_mean.csv files into the Phi_SLP table of
docs/REPRODUCTION.md: its rows, their order and their numbers are checked here cell by cell.
cmake/build_info.cmake writes the build identity of summary.json's "build": its commit and
"modified" flag are checked against git in throwaway repositories.
"""

import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]
TABLE = ROOT / "scripts" / "slp_table.py"
BUILD_INFO = ROOT / "cmake" / "build_info.cmake"

HEADER = ("n_seeds,packing_fraction_mean,packing_fraction_sem,contact_number_mean,"
          "contact_number_sem,chi_mean,chi_sem,s2_mean,s2_sem\n")


def table(*args):
    return subprocess.run(["/usr/bin/python3", str(TABLE), *args], capture_output=True,
                          text=True)


def test_slp_table_rows_sorted_and_formatted(tmp_path):
    # A mu = 1000 sweep (friction not a column: given after the file name) and a mu = 0 sweep
    # that has the column.
    frictional = tmp_path / "mu1000.csv"
    frictional.write_text(
        "particles.aspect_ratio,fluid.viscosity," + HEADER
        + "0.6,1,4,0.55912,0.00291,4.2871,0.0214,0.0781,0.0193,0.0652,0.0110\n"
        + "1,2,1,0.55708,,4.2200,,,,,\n"
        + "1,0.5,2,0.56487,0.00102,4.2821,0.0105,,,,\n")
    frictionless = tmp_path / "mu0.csv"
    frictionless.write_text(
        "particles.aspect_ratio,fluid.viscosity,contact.friction," + HEADER
        + "0.3,0.05,0,2,0.61234,0.00456,9.1234,0.0321,0.4567,0.0123,0.3001,0.0100\n")
    r = table(f"{frictional}:mu=1000", str(frictionless))
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == [
        "| μ | α | η [Pa s] | seeds | Φ | Z | χ | S₂ |",
        "|---|---|---|---|---|---|---|---|",
        "| 0 | 0.3 | 0.05 | 2 | 0.6123 ± 0.0046 | 9.12 ± 0.03 | 0.457 ± 0.012 | 0.300 ± 0.010 |",
        "| 1000 | 1 | 0.5 | 2 | 0.5649 ± 0.0010 | 4.28 ± 0.01 | – | – |",
        "| 1000 | 1 | 2 | 1 | 0.5571 | 4.22 | – | – |",
        "| 1000 | 0.6 | 1 | 4 | 0.5591 ± 0.0029 | 4.29 ± 0.02 | 0.078 ± 0.019 | 0.065 ± 0.011 |",
    ]


def test_slp_table_names_the_missing_column_and_file(tmp_path):
    f = tmp_path / "results_mean.csv"
    f.write_text("particles.aspect_ratio,fluid.viscosity," + HEADER + "1,1,1,0.55,,4.2,,,,,\n")
    r = table(str(f))
    assert r.returncode == 2
    assert "contact.friction" in r.stderr and str(f) in r.stderr
    r = table(str(tmp_path / "absent.csv"))
    assert r.returncode == 2 and "absent.csv" in r.stderr


def build_info(src, out, flags="-O3 -DNDEBUG"):
    r = subprocess.run(["cmake", f"-DSRC={src}", f"-DOUT={out}", "-DVERSION=9.8.7",
                        "-DCOMPILER=GNU 12.2.0", "-DBUILD_TYPE=Release", f"-DFLAGS={flags}",
                        "-P", str(BUILD_INFO)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out.read_text()


def git(repo, *args):
    return subprocess.run(["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t",
                           *args], capture_output=True, text=True, check=True).stdout.strip()


def test_build_info_names_the_commit_and_whether_tracked_files_changed(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    out = tmp_path / "build_info.cpp"
    # Not a git work tree: no commit to name.
    (repo / "a.txt").write_text("one\n")
    text = build_info(repo, out)
    assert '"unknown", false,' in text
    assert '"9.8.7"' in text and '"GNU 12.2.0"' in text and '"-O3 -DNDEBUG"' in text

    git(repo, "init", "-q")
    git(repo, "add", "a.txt")
    git(repo, "commit", "-q", "-m", "one")
    head = git(repo, "rev-parse", "HEAD")
    assert len(head) == 40
    assert f'"{head}", false,' in build_info(repo, out)
    # Unchanged inputs: the file is not rewritten (nothing recompiles).
    stamp = out.stat().st_mtime_ns
    build_info(repo, out)
    assert out.stat().st_mtime_ns == stamp
    # An untracked file (a build folder, a run's output) leaves the tree clean ...
    (repo / "untracked.txt").write_text("x\n")
    assert f'"{head}", false,' in build_info(repo, out)
    # ... a change to a tracked file does not.
    (repo / "a.txt").write_text("two\n")
    assert f'"{head}", true,' in build_info(repo, out)
    git(repo, "commit", "-q", "-am", "two")
    second = git(repo, "rev-parse", "HEAD")
    assert second != head
    assert f'"{second}", false,' in build_info(repo, out)

    # A tree inside another repository does not take that repository's commit.
    inner = repo / "vendored"
    inner.mkdir()
    assert '"unknown", false,' in build_info(inner, out)


def test_build_info_escapes_quotes_in_the_flags(tmp_path):
    text = build_info(tmp_path, tmp_path / "b.cpp", flags='-DNAME="x" -I\\share')
    assert '"-DNAME=\\"x\\" -I\\\\share"' in text


def test_every_example_sweeps_output_folder_is_ignored_by_git():
    # A sweep run from the source tree writes checkpoints into its `out` folder: they must never
    # be committed (only the per-case summary.json files under docs/figures/ are).
    import tomllib
    top = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--show-toplevel"],
                         capture_output=True, text=True)
    if top.returncode != 0 or pathlib.Path(top.stdout.strip()).resolve() != ROOT:
        import pytest
        pytest.skip("the source tree is not a git work tree")
    sweeps = sorted((ROOT / "examples" / "sweeps").glob("*.toml"))
    assert sweeps
    for f in sweeps:
        out = tomllib.loads(f.read_text()).get("out")
        if out is None:
            continue
        probe = f"{out}/case/checkpoint.bin"
        r = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "-q", probe])
        assert r.returncode == 0, f"{f.name}: its output folder {out}/ is not in .gitignore"


COMPARE = ROOT / "scripts" / "compare_summaries.py"


def compare(a, b):
    return subprocess.run(["/usr/bin/python3", str(COMPARE), str(a), str(b)],
                          capture_output=True, text=True)


def test_compare_summaries_ignores_wall_clock_and_build_and_nothing_else(tmp_path):
    import json
    ref = {"packing_fraction": 0.5653195659508646, "settled": True, "slab": [0.01, 0.02],
           "chi": None, "wall_seconds": 66.1, "threads": 1,
           "stages": {"fall": {"sim_time": 0.04, "wall_seconds": 1.5, "steps": 10}},
           "build": {"commit": "a" * 40}, "config": {"run": {"seed": 1}}}
    a = tmp_path / "a.json"
    a.write_text(json.dumps(ref))
    same = dict(ref, wall_seconds=70.2, build={"commit": "b" * 40},
                stages={"fall": {"sim_time": 0.04, "wall_seconds": 9.9, "steps": 10}},
                compaction_per_doubling=1e-9)
    b = tmp_path / "b.json"
    b.write_text(json.dumps(same))
    r = compare(a, b)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "keys only in" in r.stdout and "compaction_per_doubling" in r.stdout
    # One rounding step in Phi, a stage's steps, a config value, a missing key, a type change.
    for change in ({"packing_fraction": 0.5653195659508647},
                   {"stages": {"fall": {"sim_time": 0.04, "wall_seconds": 1.5, "steps": 11}}},
                   {"config": {"run": {"seed": 2}}}, {"slab": [0.01]}, {"threads": 1.0},
                   {"chi": 0.0}, {"settled": 1}):
        b.write_text(json.dumps(dict(ref, **change)))
        r = compare(a, b)
        assert r.returncode == 1, (change, r.stdout)
        assert "values differ" in r.stdout, change
    b.write_text("{not json")
    assert compare(a, b).returncode == 2
