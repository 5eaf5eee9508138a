"""Bond energy terms, the details: mu everywhere (tests elsewhere use mu = 1 or only the
totals), nodes without bonds, the round-off estimate of an energy change by its formula, the
objective triple of the Newton solvers, and the shared, read-only Hessian pattern."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.physics.conventions import bond_tension
from lmpfiber.physics.energy import (
    ROUND_OFF_ALLOWANCE,
    HessianPattern,
    bond_objective,
    energy,
    energy_and_gradient,
    energy_change,
    gradient,
    hessian,
    hessian_blocks,
    last_two,
)

from networks import args_of, random_network

MU = 1.7


def test_a_node_without_bonds_has_zero_gradient():
    """The last node has no bond: the gradient still has a row for it."""
    pos = np.array([[0.0, 0.0], [1.2, 0.0], [0.5, 0.9], [3.0, 3.0]])
    net = Network(pos, Box((6.0, 6.0)), [[0, 1], [1, 2], [2, 0]], [1.0, 1.0, 1.0])
    g = gradient(pos, *args_of(net), MU)
    assert g.shape == (4, 2)
    np.testing.assert_array_equal(g[3], [0.0, 0.0])
    np.testing.assert_allclose(g.sum(axis=0), 0.0, atol=1e-14)  # internal forces


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_change_with_mu_and_its_round_off(dim):
    net = random_network(dim, seed=5)
    x, args = net.positions, args_of(net)
    step = 1e-3 * np.random.default_rng(6).standard_normal(x.shape)
    de, tol = energy_change(x, *args, step, MU)
    assert de == pytest.approx(energy(x + step, *args, MU) - energy(x, *args, MU), rel=1e-9)
    # the estimate written out: 64 eps sum_b (|t_b| |dr_b| + |dE_b|)
    r = net.box.minimum_image(x[net.bonds[:, 1]] - x[net.bonds[:, 0]])
    dr = step[net.bonds[:, 1]] - step[net.bonds[:, 0]]
    length, moved = np.linalg.norm(r, axis=1), np.linalg.norm(r + dr, axis=1)
    rest = net.rest_lengths
    de_b = 0.5 * MU * ((moved - rest) ** 2 - (length - rest) ** 2) / rest
    t = np.abs(bond_tension(length, rest, MU))
    expected = ROUND_OFF_ALLOWANCE * np.finfo(float).eps * np.sum(
        t * np.linalg.norm(dr, axis=1) + np.abs(de_b))
    assert ROUND_OFF_ALLOWANCE == 64.0
    assert tol == pytest.approx(expected, rel=1e-6, abs=0)


@pytest.mark.parametrize("dim", [2, 3])
def test_bond_objective_is_energy_gradient_hessian_and_change(dim):
    net = random_network(dim, seed=2)
    box = net.box.with_shear_tilt(net.box.shear_tilt + 0.1)  # not the network's own box
    fun, hess, change = bond_objective(net, box, MU)
    x = net.positions.ravel()
    args = (box, net.bonds, net.rest_lengths, MU)
    for y in (x, x + 1e-3, x):  # revisit: the cache answers for the right point
        e, g = fun(y)
        e0, g0 = energy_and_gradient(y.reshape(net.positions.shape), *args)
        assert e == e0 and g.shape == (y.size,)
        np.testing.assert_array_equal(g, g0.ravel())
        np.testing.assert_array_equal(hess(y).toarray(),
                                      hessian(y.reshape(net.positions.shape), *args).toarray())
    step = 1e-4 * np.random.default_rng(3).standard_normal(x.size)  # not a translation
    de, tol = change(x, step)
    assert abs(de) > 1e-9
    assert (de, tol) == energy_change(net.positions, *args[:3], step.reshape(-1, dim), MU)
    assert de == pytest.approx(fun(x + step)[0] - fun(x)[0], rel=1e-8)


def test_last_two_remembers_the_last_two_arguments():
    """Computed once per argument while it is one of the last two seen: a, b, a, b compute
    twice; a third argument forgets the oldest."""
    calls = []
    cached = last_two(lambda x: calls.append(x.copy()) or float(x.sum()))
    a, b, c = np.zeros(3), np.ones(3), np.full(3, 2.0)
    assert [cached(a), cached(b), cached(a), cached(b)] == [0.0, 3.0, 0.0, 3.0]
    assert len(calls) == 2
    cached(c)  # remembers c, b
    cached(b)
    assert len(calls) == 3
    cached(a)  # forgotten: computed again
    assert len(calls) == 4 and np.array_equal(calls[-1], a)


def test_hessian_blocks_scale_with_mu():
    net = random_network(2, seed=1)
    one = hessian_blocks(net.positions, *args_of(net), 1.0)
    np.testing.assert_allclose(hessian_blocks(net.positions, *args_of(net), MU), MU * one,
                               rtol=1e-13, atol=1e-15)


def test_hessians_share_one_read_only_int32_pattern():
    net = random_network(3, seed=4)
    pattern = HessianPattern(net.n_nodes, 3, net.bonds)
    k = hessian_blocks(net.positions, *args_of(net))
    a, b = pattern(k), pattern(2 * k)
    for h in (a, b):
        assert h.indices.dtype == np.int32 and h.indptr.dtype == np.int32
        assert not h.indices.flags.writeable and not h.indptr.flags.writeable
    assert np.shares_memory(a.indices, b.indices) and np.shares_memory(a.indptr, b.indptr)
    np.testing.assert_allclose(b.toarray(), 2 * a.toarray(), rtol=1e-15)
