"""2D periodic Voronoi networks: topology, geometry against the seeds, dilution, LAMMPS."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import ParameterError
from lmpfiber.models import MODELS, generate, voronoi
from lmpfiber.protocol.quasistatic import strain_grid, sweep


def seeds(W: float, seed: int) -> np.ndarray:
    """The seeds voronoi() draws: the first draw of its generator."""
    return np.random.default_rng(seed).random((int(round(W * W / 2)), 2)) * W


def test_registered():
    assert MODELS["voronoi"].generator is voronoi
    assert generate("voronoi", W=8, seed=1) == voronoi(W=8, seed=1)


@pytest.mark.parametrize("W, seed", [(4, 0), (7.5, 1), (20, 2), (20, 3)])
def test_full_tessellation(W, seed):
    net = voronoi(W=W, seed=seed)
    n = int(round(W * W / 2))
    assert net.n_nodes == 2 * n and net.n_bonds == 3 * n
    assert (net.degree() == 3).all() and net.z == 3.0
    assert (net.fibers == -1).all()
    np.testing.assert_allclose(net.bond_lengths(), net.rest_lengths, rtol=1e-12)


@pytest.mark.parametrize("W, seed", [(7.5, 1), (20, 2)])
def test_nodes_and_bonds_are_voronoi_vertices_and_edges(W, seed):
    """Checked with the seeds' nearest periodic images (valid while cells are < W/2)."""
    net = voronoi(W=W, seed=seed)
    tree = cKDTree(seeds(W, seed), boxsize=W)
    # a vertex is equidistant from its three nearest seeds, the 4th is farther
    dist, _ = tree.query(net.positions, k=4)
    np.testing.assert_allclose(dist[:, 1:3], dist[:, [0, 0]], rtol=1e-9)
    assert (dist[:, 3] > dist[:, 2] * (1 + 1e-9)).all()
    # an edge midpoint is equidistant from two seeds that are nearer than any third one
    mid = net.box.wrap(net.positions[net.bonds[:, 0]] + 0.5 * net.bond_vectors())
    dm, _ = tree.query(mid, k=3)
    np.testing.assert_allclose(dm[:, 1], dm[:, 0], rtol=1e-9)
    assert (dm[:, 2] > dm[:, 1]).all()


def test_mean_edge_length_of_poisson_voronoi():
    # Poisson-Voronoi in 2D at seed density lambda: mean edge length 2 / (3 sqrt(lambda))
    lengths = np.concatenate([voronoi(W=50, seed=s).rest_lengths for s in range(2)])
    assert lengths.mean() == pytest.approx(2 / (3 * np.sqrt(0.5)), rel=0.02)


def test_large_network_reaches_the_target_z():
    """(Its generation time is measured by benchmarks/generation_time.py.)"""
    net = voronoi(W=100, seed=0, z=2.6)
    assert abs(net.z - 2.6) <= 2 / net.n_nodes


def test_dilution_and_reproducibility():
    a = voronoi(W=20, seed=1, z=2.6)
    assert abs(a.z - 2.6) <= 2 / a.n_nodes
    assert a.degree().min() >= 2 and a.degree().max() <= 3
    assert a == voronoi(W=20, seed=1, z=2.6)
    assert a != voronoi(W=20, seed=2, z=2.6)


@pytest.mark.parametrize("kwargs, name", [({"W": 3.9}, "W"), ({"W": -1}, "W"),
                                          ({"W": 10, "z": 3.1}, "z"), ({"W": 10, "z": 0}, "z")])
def test_bad_parameters(kwargs, name):
    with pytest.raises(ParameterError) as err:
        voronoi(seed=0, **kwargs)
    assert err.value.name == name


def test_lammps_matches_reference():
    net = voronoi(W=8, seed=0)
    grid = strain_grid(0.3, 0.1)
    with LammpsShear(net) as sim:
        lmp = sweep(sim, grid)
    ref = sweep(ReferenceShear(net), grid)
    assert lmp["converged"].all() and ref["converged"].all()
    rigid = ref["gamma"] >= 0.1
    assert (ref["sigma_xy"][rigid] > 5e-4).all()
    np.testing.assert_allclose(lmp["sigma_xy"][rigid], ref["sigma_xy"][rigid], rtol=1e-6)
    assert np.abs(lmp["sigma_xy"][~rigid]).max() < 1e-12
