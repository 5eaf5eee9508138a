"""The decks in templates/ run as they are with the wheel's ``lmp`` and agree with the driver."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, template_dir
from lmpfiber.io import write_data
from lmpfiber.protocol.quasistatic import strain_grid, sweep


def lmp_executable() -> str:
    exe = shutil.which("lmp") or os.path.join(os.path.dirname(sys.executable), "lmp")
    if not os.path.exists(exe):
        pytest.fail("the lammps wheel's lmp executable is not on PATH")
    return exe


def test_shear_deck_matches_python_driver(diluted12, tmp_path):
    data = tmp_path / "net.data"
    write_data(diluted12, data)
    out = tmp_path / "sweep.txt"
    # run from another folder: the deck finds its includes through -var templates
    proc = subprocess.run(
        [lmp_executable(), "-in", str(template_dir() / "shear.lmp"), "-var", "templates",
         str(template_dir()), "-var", "data", str(data), "-var", "gamma_max", "0.4",
         "-var", "dgamma", "0.05", "-var", "out", str(out)],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    deck = np.loadtxt(out)
    with LammpsShear(diluted12) as sim:
        table = sweep(sim, strain_grid(0.4, 0.05))
    np.testing.assert_allclose(deck[:, 0], table["gamma"], rtol=0, atol=1e-15)
    rigid = table["sigma_xy"].to_numpy() > 1e-8
    assert rigid.sum() >= 3
    np.testing.assert_allclose(deck[rigid, 5], table["sigma_xy"][rigid], rtol=1e-8)
    np.testing.assert_allclose(deck[~rigid, 5], 0.0, atol=1e-11)
    np.testing.assert_allclose(deck[rigid, 1], table["energy"][rigid], rtol=1e-8)


def test_templates_are_package_data():
    names = {p.name for p in Path(template_dir()).glob("*.lmp")}
    assert {"shear.lmp", "setup.lmp", "step.lmp", "deform.lmp", "relax.lmp", "restore.lmp"} <= names


def test_shear_deck_writes_the_trajectory_of_the_driver(diluted12, tmp_path):
    """``-var dump`` in the deck and ``lmpfiber shear --dump`` write the same three files."""
    from lmpfiber.cli import main
    from lmpfiber.io.trajectory_files import TrajectoryFiles
    data = tmp_path / "net.data"
    write_data(diluted12, data)
    proc = subprocess.run(
        [lmp_executable(), "-in", str(template_dir() / "shear.lmp"), "-var", "templates",
         str(template_dir()), "-var", "data", str(data), "-var", "gamma_max", "0.4",
         "-var", "dgamma", "0.05", "-var", "dump", "deck", "-var", "dump_every", "3"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert main(["shear", str(data), "--gamma-max", "0.4", "--dgamma", "0.05", "-q",
                 "-o", str(tmp_path / "sweep.csv"), "--dump", str(tmp_path / "drv.lammpstrj"),
                 "--dump-every", "3"]) == 0
    deck, drv = TrajectoryFiles.of(tmp_path / "deck"), TrajectoryFiles.of(tmp_path / "drv")
    for a, b in ((deck.atoms, drv.atoms), (deck.bonds, drv.bonds), (deck.frames, drv.frames)):
        assert a.read_bytes() == b.read_bytes(), a.name
    assert deck.atoms.read_text().count("ITEM: TIMESTEP") == 3  # states 0, 3, 6 of 0..8
    assert drv.data.is_file() and not deck.data.exists()


def test_the_deck_runs_clean(diluted12, tmp_path):
    """With -log none the deck leaves only its table, prints no warning (the image-flag check
    cannot pass for a box-spanning network and is muted around minimize), ends at gamma_max
    when it is no multiple of dgamma, and says which steps converged (fnorm <= ftol)."""
    data = tmp_path / "net.data"
    write_data(diluted12, data)
    proc = subprocess.run(
        [lmp_executable(), "-log", "none", "-in", str(template_dir() / "shear.lmp"),
         "-var", "templates", str(template_dir()), "-var", "data", str(data), "-var",
         "gamma_max", "0.055", "-var", "dgamma", "0.01", "-var", "min_style", "cg",
         "-var", "maxiter", "40"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "WARNING" not in proc.stdout + proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["net.data", "sweep.txt"]
    header = (tmp_path / "sweep.txt").read_text().splitlines()[0]
    assert header.split()[-3:] == ["iterations", "fnorm", "converged"]
    table = np.loadtxt(tmp_path / "sweep.txt")
    np.testing.assert_allclose(table[:, 0], [0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.055],
                               atol=1e-15)
    np.testing.assert_array_equal(table[:, -1], table[:, -2] <= 1e-12)
    assert not table[:, -1].all()  # 40 CG iterations are too few for some steps: they show
