"""Chains of 2-coordinated nodes as ropes: topology, exactness of the reduced energy, polish."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.physics.energy import energy, energy_and_gradient, stress
from lmpfiber.solvers import polish_bonds
from lmpfiber.solvers.chains import ChainTopology, reduce_chains

MU = 1.7


def chained_network(dim: int, seed: int = 0) -> Network:
    """Random nodes in a tilted box, bonds between near neighbours with rest lengths off by
    +-20 % (prestressed), then every other bond split into a chain of 2-4 bonds of unequal
    rest lengths (summing to the bond's) whose inner nodes sit off the bond line: chains in
    tension and slack ones, some across the periodic boundary."""
    rng = np.random.default_rng(seed)
    if dim == 2:
        box, n, cutoff = Box((5.0, 4.5), (0.7, 0.0, 0.0)), 30, 1.5
    else:
        box, n, cutoff = Box((4.0, 3.8, 4.2), (0.3, 0.7, -0.4)), 40, 1.4
    pos = list(rng.random((n, dim)) @ box.matrix.T)
    i, j = np.triu_indices(n, 1)
    r = box.minimum_image(np.asarray(pos)[j] - np.asarray(pos)[i])
    keep = np.linalg.norm(r, axis=1) < cutoff
    bonds, rest = [], []
    for k, (a, b) in enumerate(zip(i[keep], j[keep])):
        l0 = np.linalg.norm(r[keep][k]) * rng.uniform(0.8, 1.2)
        if k % 2:
            bonds.append((a, b))
            rest.append(l0)
            continue
        parts = rng.integers(2, 5)
        share = rng.uniform(0.5, 1.5, parts)
        share /= share.sum()
        ends = [a]
        for t in np.cumsum(share)[:-1]:
            pos.append(pos[a] + t * r[keep][k] + 0.1 * rng.standard_normal(dim))
            ends.append(len(pos) - 1)
        ends.append(b)
        bonds += list(zip(ends[:-1], ends[1:]))
        rest += list(l0 * share)
    return Network(np.asarray(pos), box, np.asarray(bonds), np.asarray(rest))


def test_topology_partitions_the_bonds(diluted12):
    net = diluted12
    top = ChainTopology.of(net)
    assert ChainTopology.of(net) is top  # reused
    degree = net.degree()
    counts = np.diff(top.starts)
    assert len(top.ends) > 10 and counts.min() >= 2
    np.testing.assert_array_equal(np.sort(np.r_[top.direct, top.chain_bonds]),
                                  np.arange(net.n_bonds))
    assert np.all(degree[top.inner] == 2) and np.all(degree[top.ends] != 2)
    assert len(top.inner) == len(top.chain_bonds) - len(top.ends)
    np.testing.assert_array_equal(np.sort(np.r_[top.kept, top.inner]), np.arange(net.n_nodes))
    # a chain is a walk from its first end to its second
    for c, (a, b) in enumerate(top.ends):
        node = a
        for k in range(top.starts[c], top.starts[c + 1]):
            i, j = net.bonds[top.chain_bonds[k]]
            assert node == (i if top.signs[k] > 0 else j)
            node = j if top.signs[k] > 0 else i
        assert node == b


def test_ring_without_junctions_stays_explicit():
    n = 6
    pos = np.stack([np.arange(n, dtype=float), np.zeros(n)], 1)
    net = Network(pos, Box((float(n), 3.0)), np.stack([np.arange(n), (np.arange(n) + 1) % n], 1),
                  np.ones(n))
    top = ChainTopology.of(net)
    assert len(top.ends) == 0 and len(top.kept) == n and len(top.direct) == n


@pytest.mark.parametrize("dim", [2, 3])
def test_expanded_state_has_the_reduced_energy_force_and_stress(dim):
    net = chained_network(dim)
    red = reduce_chains(net, net.positions, net.box)
    x = red.x + 0.05 * np.random.default_rng(1).standard_normal(red.x.size)
    fun = red.objective(MU)[0]
    e, g = fun(x)
    _, length = red.geometry(x)
    taut = red.rope & (length > red.rest_lengths)
    assert taut.sum() >= 3 and (red.rope & ~taut).sum() >= 3  # ropes of both kinds
    full, unlaid = red.expand(x)
    assert unlaid == 0
    np.testing.assert_array_equal(full[red.topology.kept].ravel(), x)
    # inner nodes within half a period of where they were
    moved = full[red.topology.inner] - net.positions[red.topology.inner]
    np.testing.assert_allclose(moved, net.box.minimum_image(moved), atol=1e-12)
    e_full, g_full = energy_and_gradient(full, net.box, net.bonds, net.rest_lengths, MU)
    np.testing.assert_allclose(e_full, e, rtol=1e-12)
    np.testing.assert_allclose(g_full[red.topology.kept].ravel(), g, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g_full[red.topology.inner], 0.0, atol=1e-12)
    # every slack chain bond at its rest length
    lengths = net.bond_lengths(full, net.box)
    slack_chains = np.flatnonzero(~taut[red.rope])
    for c in slack_chains:
        bonds = red.topology.chain_bonds[red.topology.starts[c]:red.topology.starts[c + 1]]
        np.testing.assert_allclose(lengths[bonds], net.rest_lengths[bonds], rtol=1e-13)
    assert abs(stress(full, net.box, net.bonds, net.rest_lengths, MU)[3]) > 1e-3


@pytest.mark.parametrize("dim", [2, 3])
def test_reduced_gradient_hessian_and_change_match_finite_differences(dim):
    net = chained_network(dim, seed=3)
    red = reduce_chains(net, net.positions, net.box)
    fun, hess, change = red.objective(MU)
    x, h = red.x, 1e-6
    _, length = red.geometry(x)
    assert np.abs(length - red.rest_lengths)[red.rope].min() > 100 * h  # no rope at its kink
    fd_g, fd_h = np.zeros(x.size), np.zeros((x.size, x.size))
    for k in range(x.size):
        dx = np.zeros(x.size)
        dx[k] = h
        fd_g[k] = (fun(x + dx)[0] - fun(x - dx)[0]) / (2 * h)
        fd_h[:, k] = (fun(x + dx)[1] - fun(x - dx)[1]) / (2 * h)
    np.testing.assert_allclose(fun(x)[1], fd_g, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(hess(x).toarray(), fd_h, rtol=1e-6, atol=1e-7)
    # steps that take ropes across their kink, both ways
    rng = np.random.default_rng(4)
    for scale in (1e-3, 0.1, 0.3):
        step = scale * rng.standard_normal(x.size)
        de, tol = change(x, step)
        np.testing.assert_allclose(de, fun(x + step)[0] - fun(x)[0], rtol=1e-10, atol=1e-13)
        assert 0 < tol < 1e-10
    _, after = red.geometry(x + step)
    assert np.any(red.rope & (length > red.rest_lengths) & (after < red.rest_lengths))
    assert np.any(red.rope & (length < red.rest_lengths) & (after > red.rest_lengths))


@pytest.mark.parametrize("dim", [2, 3])
def test_polish_bonds_reaches_a_full_network_minimum(dim):
    net = chained_network(dim, seed=2)
    x, iterations, evaluations, stop = polish_bonds(net, net.positions, net.box, mu=MU,
                                                    ftol=1e-11, maxiter=500)
    assert stop == "force 2-norm < gtol" and 0 < iterations <= evaluations
    e, g = energy_and_gradient(x, net.box, net.bonds, net.rest_lengths, MU)
    assert np.linalg.norm(g) < 1e-11
    assert e < energy(net.positions, net.box, net.bonds, net.rest_lengths, MU)


def test_chain_folded_below_its_reach_is_finished_on_the_full_network():
    """A chain of rest lengths 1 and 0.2 cannot span 0.3 with both bonds at rest (its reach
    starts at 0.8): the rope model is not exact there; the expansion leaves its inner node
    where it was, and the polish goes on over all nodes from there."""
    pos = np.array([[0.0, 0.0], [0.3, 0.0], [0.9, 0.5], [0.0, 1.0], [0.3, 1.0], [0.15, 0.6]])
    bonds = np.array([[0, 2], [2, 1], [0, 3], [1, 4], [3, 4], [0, 5], [1, 5], [3, 5], [4, 5]])
    rest = np.linalg.norm(pos[bonds[:, 1]] - pos[bonds[:, 0]], axis=1)
    rest[:2] = (1.0, 0.2)
    net = Network(pos, Box((3.0, 3.0)), bonds, rest)
    top = ChainTopology.of(net)
    assert len(top.ends) == 1 and top.inner.tolist() == [2]
    red = reduce_chains(net, pos, net.box)
    full, unlaid = red.expand(red.x)
    assert unlaid == 1
    np.testing.assert_array_equal(full, pos)
    x, iterations, _, stop = polish_bonds(net, pos, net.box, ftol=1e-12, maxiter=500)
    assert stop.startswith("ropes (") and "1 chains not laid out" in stop
    assert stop.endswith("then force 2-norm < gtol") and iterations <= 500
    assert np.linalg.norm(energy_and_gradient(x, net.box, net.bonds, net.rest_lengths)[1]) < 1e-12
    # the two runs share one iteration cap
    assert polish_bonds(net, pos, net.box, ftol=1e-30, maxiter=7)[1] == 7


def test_expansion_round_off_does_not_grow_with_the_number_of_chains():
    """Inner nodes are placed from sums within their own chain: W = 100, sheared and
    perturbed, their forces stay at the round-off of one chain (a running sum over all 1878
    chains gave 2.9e-12, above the default ftol 3.2e-12 with the junctions' share)."""
    from lmpfiber.models import triangular
    net = triangular(W=100, z=3.3, seed=1)
    box = net.box.with_shear_tilt(0.3 * net.box.lengths[1])
    pos = np.linalg.solve(net.box.matrix, net.positions.T).T @ box.matrix.T
    red = reduce_chains(net, pos, box)
    x = red.x + 0.02 * np.random.default_rng(0).standard_normal(red.x.size)
    full, unlaid = red.expand(x)
    assert unlaid == 0 and len(red.topology.ends) > 1000
    g = energy_and_gradient(full, box, net.bonds, net.rest_lengths)[1]
    assert np.linalg.norm(g[red.topology.inner]) < 5e-13


def test_near_straight_chains_stay_explicit():
    """Chains within ``straight`` of their contour are not ropes: their inner nodes stay
    degrees of freedom and their bonds direct, and the expanded state is still exact."""
    net = chained_network(2, seed=5)
    full = reduce_chains(net, net.positions, net.box)
    _, length = full.geometry(full.x)
    strain = np.abs(length / full.rest_lengths - 1.0)[full.rope]
    cut = float(np.median(strain))
    red = reduce_chains(net, net.positions, net.box, straight=cut)
    top, all_chains = red.topology, full.topology
    assert len(top.ends) == int(np.sum(strain >= cut)) < len(all_chains.ends)
    np.testing.assert_array_equal(np.sort(np.r_[top.kept, top.inner]), np.arange(net.n_nodes))
    np.testing.assert_array_equal(np.sort(np.r_[top.direct, top.chain_bonds]),
                                  np.arange(net.n_bonds))
    _, kept_length = red.geometry(red.x)
    assert np.all(np.abs(kept_length / red.rest_lengths - 1.0)[red.rope] >= cut)
    x = red.x + 0.01 * np.random.default_rng(2).standard_normal(red.x.size)
    e, g = red.objective(MU)[0](x)
    e_full, g_full = energy_and_gradient(red.expand(x)[0], net.box, net.bonds, net.rest_lengths,
                                         MU)
    np.testing.assert_allclose(e_full, e, rtol=1e-12)
    np.testing.assert_allclose(g_full[top.kept].ravel(), g, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g_full[top.inner], 0.0, atol=1e-12)


def test_polish_bonds_reduces_only_states_strained_past_rigidity(monkeypatch, diluted12):
    """Near rigidity the found state depends on the path (floppy states most of all): there
    the polish runs on the full network, and on ropes only above the rms strain gate."""
    import lmpfiber.solvers.polish as engine
    calls = []
    monkeypatch.setattr(engine, "reduce_chains",
                        lambda *a, **k: calls.append(k) or reduce_chains(*a, **k))
    net = diluted12
    rng = np.random.default_rng(0)
    for scale, reduced in ((1e-5, False), (0.05, True)):
        calls.clear()
        pos = net.positions + scale * rng.standard_normal(net.positions.shape)
        x, _, _, stop = polish_bonds(net, pos, net.box, ftol=1e-11, maxiter=500)
        assert stop == "force 2-norm < gtol"
        assert np.linalg.norm(energy_and_gradient(x, net.box, net.bonds,
                                                  net.rest_lengths)[1]) < 1e-11
        assert (len(calls) == 1) == reduced
