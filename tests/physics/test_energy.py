"""The bond energy terms (paper Eqs. 1, 3): finite differences, invariances, exact changes."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from lmpfiber import Box, Network
from lmpfiber.physics.energy import (
    energy,
    energy_and_gradient,
    energy_change,
    gradient,
    hessian,
    stress,
)

SQRT3 = np.sqrt(3.0)
VOIGT_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (0, 2): 4, (1, 2): 5}
from networks import args_of, deformed, random_network


# -- energy functions ---------------------------------------------------------------------------
def test_single_bond_across_boundary():
    box = Box((4.0, 4.0))
    pos = np.array([[0.2, 1.0], [3.5, 1.0]])  # minimum image r = -0.7 e_x, l = 0.7
    bonds, rest, mu = np.array([[0, 1]]), np.array([0.5]), 2.0
    tension = mu * (0.7 - 0.5) / 0.5
    assert energy(pos, box, bonds, rest, mu) == pytest.approx(mu / 2 * 0.2 ** 2 / 0.5,
                                                              rel=1e-14)
    np.testing.assert_allclose(gradient(pos, box, bonds, rest, mu),
                               [[tension, 0.0], [-tension, 0.0]], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(stress(pos, box, bonds, rest, mu),
                               [tension * 0.7 / 16.0, 0, 0, 0, 0, 0], rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_matches_finite_differences(dim):
    net = random_network(dim)
    x, h = net.positions, 1e-6
    fd = np.zeros(x.size)
    for k in range(x.size):
        dx = np.zeros(x.size)
        dx[k] = h
        fd[k] = (energy(x + dx.reshape(x.shape), *args_of(net), 1.7)
                 - energy(x - dx.reshape(x.shape), *args_of(net), 1.7)) / (2 * h)
    grad = gradient(x, *args_of(net), 1.7)
    assert np.abs(grad).max() > 0.1  # prestressed
    np.testing.assert_allclose(grad.ravel(), fd, rtol=1e-7, atol=1e-8)
    e, g = energy_and_gradient(x, *args_of(net), 1.7)
    assert e == energy(x, *args_of(net), 1.7)
    np.testing.assert_array_equal(g, grad)


@pytest.mark.parametrize("dim", [2, 3])
def test_hessian_matches_finite_differences(dim):
    net = random_network(dim)
    x, h = net.positions, 1e-5
    hess = hessian(x, *args_of(net), 1.7)
    assert hess.format == "csr" and hess.shape == (x.size, x.size)
    fd = np.zeros((x.size, x.size))
    for k in range(x.size):
        dx = np.zeros(x.size)
        dx[k] = h
        fd[:, k] = (gradient(x + dx.reshape(x.shape), *args_of(net), 1.7)
                    - gradient(x - dx.reshape(x.shape), *args_of(net), 1.7)).ravel() / (2 * h)
    dense = hess.toarray()
    np.testing.assert_allclose(dense, dense.T, rtol=0, atol=1e-14)
    np.testing.assert_allclose(dense, fd, rtol=1e-6, atol=1e-8)
    assert np.linalg.eigvalsh(dense).min() < -1e-3  # compressed bonds: indefinite


@pytest.mark.parametrize("dim", [2, 3])
def test_stress_is_energy_derivative_of_affine_strain(dim):
    """sigma_ab = (1/V) dE/d eps for x -> (1 + eps e_a e_b^T) x at fixed reduced coordinates;
    (a, b) = (x, y) in 2D and (x, z) in 3D is the simple shear dE/dgamma."""
    net = random_network(dim)
    sigma = stress(net.positions, *args_of(net), 1.7)
    h = 1e-6
    for (a, b), k in VOIGT_INDEX.items():
        if b >= dim:
            assert sigma[k] == 0.0
            continue
        e_plus = energy(*deformed(net.positions, net.box, a, b, h), net.bonds, net.rest_lengths,
                        1.7)
        e_minus = energy(*deformed(net.positions, net.box, a, b, -h), net.bonds,
                         net.rest_lengths, 1.7)
        assert sigma[k] == pytest.approx((e_plus - e_minus) / (2 * h) / net.box.volume,
                                         rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_invariant_under_translation_and_tilt_flip(dim):
    net = random_network(dim)
    e, g = energy_and_gradient(net.positions, *args_of(net))
    shifted = net.positions + np.linspace(-7.3, 11.1, dim)
    e_s, g_s = energy_and_gradient(shifted, *args_of(net))
    assert e_s == pytest.approx(e, rel=1e-12)
    np.testing.assert_allclose(g_s, g, rtol=0, atol=1e-12)
    box = net.box
    flipped = box.with_shear_tilt(box.shear_tilt - box.lengths[0])
    assert net.bond_lengths().max() < 0.5 * flipped.min_width  # minimum image still valid
    e_f, g_f = energy_and_gradient(net.positions, flipped, net.bonds, net.rest_lengths)
    assert e_f == pytest.approx(e, rel=1e-12)
    np.testing.assert_allclose(g_f, g, rtol=0, atol=1e-12)
    np.testing.assert_allclose(stress(net.positions, flipped, net.bonds, net.rest_lengths),
                               stress(net.positions, *args_of(net)), rtol=0, atol=1e-13)


def test_hessian_pattern_is_fixed_and_stores_the_diagonal():
    """Every Hessian of a network has one CSR pattern, with each diagonal entry stored (also
    the explicit zeros of a bond along x and of a node without bonds), so the factorization's
    analysis is reused; a matrix missing diagonal entries is factored too."""
    from lmpfiber.physics.energy import HessianPattern
    from lmpfiber.solvers.factorization import ShiftedHessian
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8], [2.0, 2.0]])  # node 3 has no bonds
    net = Network(pos, Box((4.0, 4.0)), np.array([[0, 1], [1, 2], [2, 0]]), np.ones(3))
    pattern = HessianPattern(4, 2, net.bonds)
    hs = [hessian(p, *args_of(net)) for p in (pos, pos + [[0.0, 0.1], [0, 0], [0, 0], [0, 0]])]
    for h in hs:
        assert h.has_sorted_indices
        assert np.array_equal(h.indptr, hs[0].indptr) and np.array_equal(h.indices, hs[0].indices)
        rows = np.repeat(np.arange(8), np.diff(h.indptr))
        assert set(range(8)) <= set(h.indices[h.indices == rows])  # diagonal stored
    row0 = hs[0].indices[hs[0].indptr[0]:hs[0].indptr[1]]  # x0-y1: bond 0-1 along x only
    assert 3 in row0 and hs[0][0, 3] == 0.0
    assert np.array_equal(pattern(np.zeros((3, 2, 2))).indptr, hs[0].indptr)
    dense = hs[1].toarray()
    sparse_missing = sp.csr_matrix(dense)  # zeros dropped: node 3's diagonal is missing
    solve = ShiftedHessian(sparse_missing, 1e-3).factor(1.0)
    b = np.arange(8.0)
    np.testing.assert_allclose(solve(b), np.linalg.solve(dense + np.eye(8), b), rtol=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_change_is_exact_where_the_difference_of_totals_is_not(dim):
    """E(x + p) - E(x): equal to the difference of totals for a large step; for a tiny step on
    a stressed network equal to g.p + p.H.p / 2 (exact to O(|p|^3) ~ 1e-33), which the
    difference of totals misses by its round-off."""
    net = random_network(dim, seed=3)
    x = net.positions
    rng = np.random.default_rng(4)
    big = 1e-2 * rng.standard_normal(x.shape)
    de, tol = energy_change(x, *args_of(net), big)
    assert de == pytest.approx(energy(x + big, *args_of(net)) - energy(x, *args_of(net)),
                               rel=1e-10)
    tiny = 1e-11 * rng.standard_normal(x.shape)
    g = gradient(x, *args_of(net)).ravel()
    quadratic = g @ tiny.ravel() + 0.5 * tiny.ravel() @ (hessian(x, *args_of(net)) @ tiny.ravel())
    de, tol = energy_change(x, *args_of(net), tiny)
    assert abs(de - quadratic) <= tol and tol < 1e-6 * abs(quadratic)
    total = energy(x + tiny, *args_of(net)) - energy(x, *args_of(net))
    assert abs(total - quadratic) > abs(de - quadratic)
