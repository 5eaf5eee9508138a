"""The accuracy-vs-cost table's choice of reference (benchmarks/accuracy_vs_cost.py, no LAMMPS
runs): a plain-FIRE run that gave no K_c is not a reference and is marked unfinished."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

SCRIPT = Path(__file__).parents[2] / "benchmarks" / "accuracy_vs_cost.py"


@pytest.fixture(scope="module")
def avc():
    pytest.importorskip("lammps")  # the script imports the LAMMPS driver
    spec = importlib.util.spec_from_file_location("accuracy_vs_cost", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(name, gamma_c, K_c, sigma=(1e-6, 2e-6)):
    return {"name": name, "gamma_c": gamma_c, "K_c": K_c, "seconds": 1.0, "evaluations": 10,
            "iterations": 10, "bracket": [(0.3, sigma[0]), (0.4, sigma[1])]}


def test_unfinished_fire_is_no_reference(avc):
    runs = {"fire:1e-12": _run("fire:1e-12", 0.3855664, math.nan),
            "newton:1e-10": _run("newton:1e-10", 0.38556608, 0.0369),
            "newton:1e-12": _run("newton:1e-12", 0.38556610, 0.0368, (1e-6, 2.2e-6)),
            "fire:1e-13": {"name": "fire:1e-13", "failed": "not converged", "seconds": 5.0}}
    assert avc.reference_of(runs) == "newton:1e-12"
    lines = avc.table({"50": runs}).splitlines()
    row = {line.split(" | ")[1]: line.split(" | ") for line in lines[2:]}
    assert row["fire:1e-12 (unfinished: K_c not obtained)"][2] == f"{3e-7 / 0.38556610:.1e}"
    assert row["newton:1e-12 (reference)"][2:5] == ["0.0e+00"] * 3
    assert row["newton:1e-10"][4] == f"{0.2 / 2.2:.1e}"  # sigma: max over the bracket
    runs["fire:1e-13"] = _run("fire:1e-13", 0.38556610, 0.0368)
    assert avc.reference_of(runs) == "fire:1e-13"  # a finished FIRE run comes first


def test_provenance_names_the_ladder_and_code_of_newton_rows(avc):
    """The table's header states which Newton ladder and code made the newton-family rows (not
    the FIRE ones, which record the same settings), and the CPU column is '-' for entries
    older than that record."""
    fire = {**_run("fire:1e-12", 0.38, 0.03), "newton": [20, 200, 20000]}
    settle = {**_run("settle:1e-12", 0.38, 0.03), "newton": [20, 2000, 2000], "code": "abc",
              "cpu_seconds": 2.5}
    old = {**_run("newton:1e-12", 0.38, 0.03), "newton": [20, 200, 20000]}
    cache = {"20": {"fire:1e-12": fire, "settle:1e-12": settle}, "50": {"newton:1e-12": old}}
    assert avc.provenance(cache) == ("ladder (20, 2000, 2000), code abc: triangular W=20; "
                                     "ladder (20, 200, 20000), code not recorded: "
                                     "triangular W=50")
    rows = {line.split(" | ")[1]: line.split(" | ") for line in avc.table(cache).splitlines()[2:]}
    assert rows["settle:1e-12"][6] == "2.5" and rows["fire:1e-12 (reference)"][6] == "-"
