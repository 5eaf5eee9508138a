"""Trajectories in MDAnalysis: the dump round trip against the driver's own states."""

from __future__ import annotations

import shutil

import MDAnalysis as mda
import numpy as np
import pytest

import lmpfiber
from lmpfiber.analysis.trajectory import frame_state, frame_table, load_trajectory
from lmpfiber.analysis.trajectory_source import critical_pairs, open_frames, sweep_moduli
from lmpfiber.errors import DataFileError, ParameterError
from lmpfiber.io.trajectory_files import TrajectoryFiles
from lmpfiber.physics.shear import differential_modulus
from pages import run_block
from trajectories import sheared


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return sheared(tmp_path_factory.mktemp("traj"))


def test_frames_are_the_driver_states(run):
    u = lmpfiber.load_trajectory(run.data, run.dump)
    assert isinstance(u, mda.Universe)
    assert u.trajectory.n_frames == len(run.table) == 11
    assert u.atoms.n_atoms == run.network.n_nodes and len(u.bonds) == run.network.n_bonds
    for ts in u.trajectory:
        k = ts.frame
        assert ts.data["gamma"] == run.table["gamma"][k]
        np.testing.assert_allclose(ts.data["positions"], run.positions[k], rtol=0, atol=1e-12)
        assert ts.data["box"] == run.boxes[k]
        assert ts.data["stress"][3] == pytest.approx(run.table["sigma_xy"][k], rel=1e-12,
                                                     abs=1e-18)
        # MDAnalysis's own float32 positions, the cell's lower corner moved to 0 (z + 0.5)
        np.testing.assert_allclose(u.atoms.positions[:, :2], run.positions[k], atol=2e-5)
        np.testing.assert_allclose(u.atoms.positions[:, 2], 0.5)


def test_bond_tensions_in_universe_order(run):
    u = load_trajectory(run.data, run.dump)
    net = run.network
    pairs = {tuple(sorted(b)): i for i, b in enumerate(net.bonds.tolist())}
    order = [pairs[tuple(sorted(b))] for b in u.bonds.indices.tolist()]
    ts = u.trajectory[-1]
    np.testing.assert_allclose(ts.data["bond_tension"], run.tensions[-1][order], rtol=0,
                               atol=1e-12)
    lengths = net.bond_lengths(run.positions[-1], run.boxes[-1])[order]
    np.testing.assert_allclose(ts.data["bond_length"], lengths, rtol=0, atol=1e-12)
    # MDAnalysis's own minimum-image bond lengths in the sheared (triclinic) box, float32
    np.testing.assert_allclose(u.bonds.values(pbc=True), lengths, rtol=2e-5)
    state = frame_state(u, -1)
    np.testing.assert_allclose(state.tensions, run.tensions[-1], rtol=0, atol=1e-12)
    assert state.index == 10 and (state.tensions > 1e-4).any()


def test_frame_table_and_errors(run, tmp_path):
    u = load_trajectory(run.data, run.dump.with_suffix(""))  # the stem names it too
    table = frame_table(u)
    assert table["frame"].tolist() == list(range(11))
    np.testing.assert_array_equal(table["gamma"], run.table["gamma"])
    with pytest.raises(ParameterError) as err:
        frame_state(u, 11)
    assert err.value.name == "frame"
    with pytest.raises(DataFileError, match="missing"):
        load_trajectory(run.data, tmp_path / "none.lammpstrj")
    # a frames table one frame short
    files = TrajectoryFiles.of(run.dump)
    cut = TrajectoryFiles.of(tmp_path / "cut")
    for a, b in ((files.atoms, cut.atoms), (files.bonds, cut.bonds)):
        shutil.copy(a, b)
    cut.frames.write_text("".join(files.frames.read_text().splitlines(True)[:-1]))
    with pytest.raises(DataFileError, match="number of frames"):
        load_trajectory(run.data, cut.atoms)


def test_open_frames_of_a_dump(run):
    frames = open_frames(run.dump, gamma_c=0.27)
    assert len(frames) == 11
    info = frames.info
    sigma = run.table["sigma_xy"].to_numpy()
    np.testing.assert_allclose(info["K"], differential_modulus(run.table["gamma"], sigma),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(info["excess"], run.table["gamma"] - 0.27)
    assert critical_pairs(info) == {"below": (4, 5), "at": (6, 7), "above": (7, 8)}
    assert critical_pairs(open_frames(run.dump).info) == {}  # no gamma_c, no pairs


def test_sweep_moduli_restart_where_the_strain_turns():
    gamma = np.array([0.0, 0.1, 0.2, -0.1, -0.2, -0.4])
    sigma = np.array([0.0, 1.0, 3.0, -1.0, -2.0, -6.0])
    K = sweep_moduli(gamma, sigma)
    np.testing.assert_allclose(K[:3], differential_modulus(gamma[:3], sigma[:3]))
    np.testing.assert_allclose(K[3:], differential_modulus(gamma[3:], sigma[3:]))


def test_the_docs_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = run_block("docs/trajectories.md", "## MDAnalysis")
    assert namespace["last"].index == 10 and namespace["gamma"] == 0.5
    assert len(namespace["f"]) == len(namespace["lengths"]) == namespace["net"].n_bonds
