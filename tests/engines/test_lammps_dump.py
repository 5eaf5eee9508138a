"""The driver's trajectory: frames of the states asked for, the relaxations unchanged."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.errors import ParameterError
from lmpfiber.io import read_data
from lmpfiber.io.trajectory_files import TrajectoryFiles, frame_box, read_bond_frames, read_frames
from lmpfiber.protocol.quasistatic import strain_grid, sweep


def atom_frames(path) -> np.ndarray:
    """x y of every frame of an atom dump (N atoms sorted by id), float64."""
    lines = path.read_text().splitlines()
    n = int(lines[3])
    blocks = [lines[k + 9: k + 9 + n] for k in range(0, len(lines), n + 9)]
    return np.array([np.loadtxt(b)[:, 2:4] for b in blocks])


def test_dump_leaves_the_sweep_bit_identical(diluted8, tmp_path):
    grid = strain_grid(0.45, 0.05)
    with LammpsShear(diluted8) as sim:
        plain = sweep(sim, grid)
    held = []
    with LammpsShear(diluted8, dump=tmp_path / "t.lammpstrj") as sim:
        def record(row):
            assert sim.write_frame() == len(held)
            held.append((sim.positions(), sim.box))
        dumped = sweep(sim, grid, progress=record)
        assert sim.frames == len(grid) + 1
    pd.testing.assert_frame_equal(plain, dumped)
    files = TrajectoryFiles.of(tmp_path / "t")
    frames, bonds = read_frames(files.frames), read_bond_frames(files.bonds)
    assert len(frames) == len(bonds.steps) == len(plain) == 10
    np.testing.assert_array_equal(frames["gamma"], plain["gamma"])
    np.testing.assert_array_equal(frames["sigma_xy"], plain["sigma_xy"])
    x = atom_frames(files.atoms)
    for k, (pos, box) in enumerate(held):
        assert np.array_equal(x[k], pos)  # 17 digits: exactly the driver's positions
        assert frame_box(frames.iloc[k], 2) == box
    assert read_data(files.data) == diluted8


def test_frame_after_restore_is_the_restored_state(diluted8, tmp_path):
    """After restore_state the frame is of the restored positions (forces evaluated for it),
    and the next relaxation starts from exactly the restored state."""
    with LammpsShear(diluted8) as ref:
        ref.step_to(0.3)
        saved = ref.save_state()
        ref.step_to(0.4)
        ref.restore_state(saved)
        expect = ref.step_to(0.35)
        expect_x = ref.positions()
    with LammpsShear(diluted8, dump=tmp_path / "r") as sim:
        first = sim.step_to(0.3)
        saved = sim.save_state()
        sim.step_to(0.4)
        sim.restore_state(saved)
        sim.write_frame()
        got = sim.step_to(0.35)
        assert np.array_equal(sim.positions(), expect_x)
    assert got == expect
    files = TrajectoryFiles.of(tmp_path / "r")
    assert np.array_equal(atom_frames(files.atoms)[0], saved.positions)
    row = read_frames(files.frames).iloc[0]
    assert row["gamma"] == 0.3
    # energy and stress of the restored state, not of the 0.4 state LAMMPS held before
    assert first.sigma("xy") > 1e-4
    assert row["energy"] == pytest.approx(first.energy, rel=1e-12)
    assert row["sigma_xy"] == pytest.approx(first.sigma("xy"), rel=1e-10)


def test_write_frame_needs_a_dump(diluted8):
    with LammpsShear(diluted8) as sim:
        with pytest.raises(ParameterError) as err:
            sim.write_frame()
    assert err.value.name == "dump"
