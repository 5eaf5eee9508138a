"""Property tests (hypothesis) of the generators: any valid W, z and seed gives a network at
the target z within the documented tolerance (one bond, |z - target| <= 2 / N), with no
dangling bonds and consistent periodic images (every rest length is the minimum-image length
of its bond, shorter than half a box period); the memory estimate bounds the measured peak;
the percolation test agrees with an independent one."""

from __future__ import annotations

import tracemalloc
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from lmpfiber.errors import PercolationWarning
from lmpfiber.models import MODELS, merge_collinear, mikado, triangular, voronoi
from lmpfiber.models.percolation import spanning_axes

SEEDS = st.integers(0, 2**63 - 1)


def _consistent(net) -> None:
    assert net.n_bonds and net.degree().min() >= 2  # no dangling bond, no isolated node
    np.testing.assert_allclose(net.bond_lengths(), net.rest_lengths, rtol=1e-12)
    reach = net.rest_lengths[:, None] * np.abs(
        np.linalg.solve(net.box.matrix, (net.bond_vectors() / net.bond_lengths()[:, None]).T).T)
    assert reach.max() < 0.5
    frac = np.linalg.solve(net.box.matrix, (net.positions - net.box.origin).T)
    assert frac.min() >= -1e-12 and frac.max() < 1 + 1e-12  # inside the box


def _quiet(make, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PercolationWarning)
        return make(**kwargs)


@settings(max_examples=20, deadline=None)
@given(W=st.integers(3, 10).map(lambda k: 2 * k), z=st.floats(2.4, 5.0), seed=SEEDS,
       prune_after=st.booleans())
def test_triangular(W, z, seed, prune_after):
    net = _quiet(triangular, W=W, z=z, seed=seed, prune_after=prune_after)
    _consistent(net)
    if prune_after:  # cut to z, then pruned: above the target (docs: triangular)
        assert net.z >= z - 2 / net.n_nodes
    else:
        assert abs(net.z - z) <= 2 / net.n_nodes


@settings(max_examples=15, deadline=None)
@given(W=st.floats(4.0, 14.0), z=st.floats(2.2, 3.0), seed=SEEDS)
def test_voronoi(W, z, seed):
    net = _quiet(voronoi, W=W, z=z, seed=seed)
    _consistent(net)
    assert abs(net.z - z) <= 2 / net.n_nodes


@settings(max_examples=15, deadline=None)
@given(W=st.floats(10.0, 24.0), fraction=st.floats(0.0, 1.0), seed=SEEDS)
def test_mikado(W, fraction, seed):
    full = mikado(W=W, seed=seed)
    _consistent(full)
    z = 3.0 + fraction * (full.z_crosslinks - 3.0)
    net = _quiet(mikado, W=W, z=z, seed=seed)
    _consistent(net)
    crosslinks = int((net.degree() >= 3).sum())
    assert abs(net.z_crosslinks - z) <= 2 / crosslinks
    assert merge_collinear(net) is net


def _winds_oddly(net, axis: int) -> bool:
    """Independent test: a loop winds an odd number of times along ``axis`` iff the node's
    two copies in the box doubled along ``axis`` are connected."""
    n, raw = net.n_nodes, net.positions[net.bonds[:, 1]] - net.positions[net.bonds[:, 0]]
    crossed = np.rint(np.linalg.solve(net.box.matrix, (net.bond_vectors() - raw).T).T)
    odd = crossed[:, axis].astype(int) % 2
    a = np.r_[net.bonds[:, 0], net.bonds[:, 0] + n]
    b = np.r_[net.bonds[:, 1] + n * odd, net.bonds[:, 1] + n * (1 - odd)]
    _, label = connected_components(sp.coo_matrix((np.ones(len(a)), (a, b)),
                                                  shape=(2 * n, 2 * n)), directed=False)
    return bool((label[:n] == label[n:]).any())


@settings(max_examples=20, deadline=None)
@given(W=st.integers(4, 8).map(lambda k: 2 * k), z=st.floats(2.1, 3.5), seed=SEEDS)
def test_percolation_agrees_with_the_doubled_box(W, z, seed):
    net = _quiet(triangular, W=W, z=z, seed=seed)
    spans = spanning_axes(net)
    for axis in range(2):
        if _winds_oddly(net, axis):
            assert spans[axis]


def test_a_network_below_percolation_is_named():
    with pytest.warns(PercolationWarning, match="does not span its periodic box along x, y"):
        triangular(W=10, z=2.3, seed=1)
    assert spanning_axes(triangular(W=10, seed=1)).all()


@pytest.mark.parametrize("model, params", [("triangular", dict(W=80, z=3.3)),
                                           ("mikado", dict(W=40)), ("voronoi", dict(W=30))])
def test_memory_estimate_bounds_the_peak(model, params):
    entry = MODELS[model]
    tracemalloc.start()
    try:
        entry.generator(seed=1, **params)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    defaults = {"density": 7.0, "length": None}
    estimate = entry.memory({**defaults, **params})
    assert peak <= estimate <= 6 * peak
