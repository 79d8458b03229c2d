"""The study scripts of scripts/ against exact expectations (run with the module's tests).

scripts/slp_table.py turns the sweeps' results_mean.csv files into the Phi_SLP table of
docs/REPRODUCTION.md: its rows, their order and their numbers are checked here cell by cell.
"""

import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]
TABLE = ROOT / "scripts" / "slp_table.py"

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
