"""L D L^T factorizations of shifted Hessians (qdldl): inertia, solves, reuse."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from lmpfiber import Box, Network
from lmpfiber.physics.energy import (
    hessian,
)

SQRT3 = np.sqrt(3.0)
VOIGT_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (0, 2): 4, (1, 2): 5}
from networks import args_of, random_network


def test_shifted_hessian_inertia_and_solve():
    """H + s I factored by L D L^T: None exactly when it is not positive definite; the solve
    matches a dense one; the smallest positive definite shift is floor 8^k; a Hessian of the
    same network reuses the analysis of the pattern."""
    from lmpfiber.solvers.factorization import ShiftedHessian
    n = 8  # a straight chain compressed by 10 %: a saddle (as above)
    pos = np.stack([np.arange(n, dtype=float), np.zeros(n)], 1)
    net = Network(pos, Box((float(n), float(n))), np.stack([np.arange(n), (np.arange(n) + 1) % n], 1),
                  np.full(n, 1.1))
    h = hessian(pos, *args_of(net))
    dense = h.toarray()
    lowest = np.linalg.eigvalsh(dense).min()
    assert lowest < -0.05
    shifted = ShiftedHessian(h, 1e-6)
    assert shifted.factor(-lowest * 0.99) is None
    solve = shifted.factor(-lowest * 1.01)
    b = np.random.default_rng(1).standard_normal(h.shape[0])
    exact = np.linalg.solve(dense + (-lowest * 1.01) * np.eye(len(b)), b)
    np.testing.assert_allclose(solve(b), exact, rtol=1e-8, atol=1e-10 * np.abs(exact).max())
    shift, _ = shifted.positive_definite()
    k = np.log(shift / 1e-6) / np.log(8.0)
    assert k == pytest.approx(round(k)) and shift > -lowest >= shift / 8
    again = ShiftedHessian(2 * h, 1e-6)  # same pattern
    assert again._ldl is shifted._ldl and again.factor(-2 * lowest * 1.01) is not None


def test_shifted_hessian_keeps_its_factorizations_valid():
    """Factorizations share two solver slots per pattern: the positive definite one survives
    other shifts, and a solver overwritten by another Hessian of the same pattern is made
    again, so every solve is that of its own matrix."""
    from lmpfiber.solvers.factorization import ShiftedHessian
    net = random_network(2, seed=5)
    x = net.positions
    rng = np.random.default_rng(6)
    hs = [hessian(x + 0.05 * rng.standard_normal(x.shape), *args_of(net)) for _ in range(2)]
    b = rng.standard_normal(hs[0].shape[0])

    def exact(h, s):
        return np.linalg.solve(h.toarray() + s * np.eye(len(b)), b)

    a, c = (ShiftedHessian(h, 1e-3) for h in hs)
    assert a._ldl is c._ldl
    shift_a, _ = a.positive_definite()
    for s in (shift_a * 3, shift_a * 7):  # other shifts of a: its pd factorization stays
        a.factor(s)
        assert a._ldl.valid(a._pd[2])
        np.testing.assert_allclose(a.positive_definite()[1](b), exact(hs[0], shift_a), rtol=1e-8)
    shift_c, solve_c = c.positive_definite()  # c factors in between: a's solvers are remade
    c.factor(shift_c * 5)
    np.testing.assert_allclose(a.positive_definite()[1](b), exact(hs[0], shift_a), rtol=1e-8)
    np.testing.assert_allclose(a.factor(shift_a * 7)(b), exact(hs[0], shift_a * 7), rtol=1e-8)
    np.testing.assert_allclose(c.positive_definite()[1](b), exact(hs[1], shift_c), rtol=1e-8)


def test_shifted_hessian_of_other_patterns_duplicates_and_zero_pivots():
    """Matrices of the same size but another pattern get their own analysis, alternating
    correctly; duplicate CSR entries are summed; a first factorization meeting a zero pivot
    (qdldl's analysis raises) is analysed on a safe matrix and then reports no positive
    definiteness, the next shift is factored."""
    from lmpfiber.solvers import factorization
    rng = np.random.default_rng(7)
    b = rng.standard_normal(6)
    dense = [np.diag([2.0, 3, 4, 5, 6, 7]), np.diag([2.0, 3, 4, 5, 6, 7])]
    dense[0][0, 5] = dense[0][5, 0] = 1.0
    dense[1][1, 2] = dense[1][2, 1] = -1.5
    for _ in range(2):  # alternate the two patterns
        for d in dense:
            solve = factorization.ShiftedHessian(sp.csr_matrix(d), 1e-6).factor(0.1)
            np.testing.assert_allclose(solve(b), np.linalg.solve(d + 0.1 * np.eye(6), b), rtol=1e-12)
    rows, cols = np.nonzero(dense[1])
    counts = np.bincount(rows, minlength=6)  # every entry stored twice, as two halves
    halves = sp.csr_matrix((dense[1][rows, cols].repeat(2) / 2, cols.repeat(2),
                            np.r_[0, np.cumsum(2 * counts)]), shape=(6, 6))
    assert halves.nnz == 2 * len(rows)
    shifted = factorization.ShiftedHessian(halves, 1e-6)
    for s in (0.1, 0.7):
        np.testing.assert_allclose(shifted.factor(s)(b), np.linalg.solve(dense[1] + s * np.eye(6), b),
                                   rtol=1e-12)
    factorization.Factorizations.clear()  # a fresh analysis, of a matrix with a zero pivot
    swap = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    shifted = factorization.ShiftedHessian(swap, 1e-6)
    assert shifted.factor(0.0) is None
    np.testing.assert_allclose(shifted.factor(2.0)(np.array([1.0, 2.0])),
                               np.linalg.solve([[2.0, 1.0], [1.0, 2.0]], [1.0, 2.0]), rtol=1e-12)
