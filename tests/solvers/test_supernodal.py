"""The supernodal (CHOLMOD) backend of the shifted Hessians, the backend choice of
polish_bonds and the cost tally."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from lmpfiber import Box, Network
from lmpfiber.errors import ParameterError
from lmpfiber.physics.energy import hessian
from lmpfiber.solvers.factorization import Factorizations, ShiftedHessian
from lmpfiber.solvers.polish import factorization_backend, polish_bonds
from lmpfiber.solvers.supernodal import SupernodalFactorizations
from lmpfiber.solvers.tally import tally

from networks import args_of, random_network


def compressed_ring(n: int = 8) -> tuple[sp.csr_matrix, float]:
    """Hessian of a straight periodic chain compressed by 10 % (a saddle) and its lowest
    eigenvalue."""
    pos = np.stack([np.arange(n, dtype=float), np.zeros(n)], 1)
    net = Network(pos, Box((float(n), float(n))),
                  np.stack([np.arange(n), (np.arange(n) + 1) % n], 1), np.full(n, 1.1))
    h = hessian(pos, *args_of(net))
    return h, float(np.linalg.eigvalsh(h.toarray()).min())


def test_supernodal_positive_definiteness_and_solves_match_dense():
    """CHOLMOD's factorization exists exactly when H + s I is positive definite; its solves
    (vectors and blocks) match dense ones; qdldl and CHOLMOD find the same smallest positive
    definite shift floor 8^k."""
    h, lowest = compressed_ring()
    assert lowest < -0.05
    shifted = ShiftedHessian(h, 1e-6, SupernodalFactorizations)
    assert isinstance(shifted._ldl, SupernodalFactorizations)
    assert shifted.factor(-lowest * 0.99) is None
    solve = shifted.factor(-lowest * 1.01)
    rng = np.random.default_rng(1)
    dense = h.toarray() + (-lowest * 1.01) * np.eye(h.shape[0])
    for b in (rng.standard_normal(h.shape[0]), rng.standard_normal((h.shape[0], 3))):
        np.testing.assert_allclose(solve(b), np.linalg.solve(dense, b), rtol=1e-9, atol=1e-12)
    assert shifted.positive_definite()[0] == ShiftedHessian(h, 1e-6).positive_definite()[0]
    assert shifted.factor(np.nan) is None


def test_supernodal_slots_keep_the_positive_definite_factorization():
    """Two solver slots per pattern, as with qdldl: the positive definite factorization of one
    Hessian survives other shifts, and one overwritten by another Hessian is made again."""
    net = random_network(3, seed=5)
    rng = np.random.default_rng(6)
    hs = [hessian(net.positions + 0.05 * rng.standard_normal(net.positions.shape),
                  *args_of(net)) for _ in range(2)]
    b = rng.standard_normal(hs[0].shape[0])
    a, c = (ShiftedHessian(h, 1e-3, SupernodalFactorizations) for h in hs)
    assert a._ldl is c._ldl and a._ldl is not Factorizations.of(hs[0].tocsr())
    shift_a, _ = a.positive_definite()
    exact = np.linalg.solve(hs[0].toarray() + shift_a * np.eye(len(b)), b)
    a.factor(3 * shift_a)
    np.testing.assert_allclose(a.positive_definite()[1](b), exact, rtol=1e-8)
    shift_c, _ = c.positive_definite()
    c.factor(5 * shift_c)
    np.testing.assert_allclose(a.positive_definite()[1](b), exact, rtol=1e-8)


@pytest.mark.parametrize("backend", [Factorizations, SupernodalFactorizations])
def test_first_search_starts_where_the_last_first_search_ended(backend):
    """A polish's first shift search (no hint) with CHOLMOD starts from the exponent the last
    first search found: the shift of the search from the floor, in 2 factorizations instead
    of k + 1 when it stays, and from below or above when it moved; qdldl searches from the
    floor every time."""
    h, lowest = compressed_ring()
    floor = 1e-9
    scales = (1.0, 1.0, 1e-3, 1.0, 1e-6)
    want = [ShiftedHessian(h * f, floor).positive_definite()[0] for f in scales]
    backend.clear()
    counts, found = [], []
    for f in scales:
        before = tally().factorizations
        found.append(ShiftedHessian(h * f, floor, backend).start(None)[0])
        counts.append(tally().factorizations - before)
    assert found == want and len(set(want)) == 3
    k = [round(np.log(w / floor) / np.log(8.0)) for w in want]
    assert k[0] >= 5 and counts[0] == k[0] + 1
    if backend.REMEMBER_START:
        def down(a, b):  # a, a - 1, .., b positive definite, then b - 1 (if b > 0) not
            return a - b + 1 + (b > 0)
        assert counts[1:] == [down(k[0], k[1]), down(k[1], k[2]), k[3] - k[2] + 1,
                              down(k[3], k[4])]
    else:
        assert counts == [j + 1 for j in k]


def test_polish_bonds_backends_agree_and_auto_follows_the_dimension():
    """polish_bonds relaxes a prestressed 3D network to the same minimum with either backend;
    'auto' is CHOLMOD in 3D and qdldl in 2D; the tally counts attempts and factorizations;
    an unknown backend is refused by name."""
    assert factorization_backend("auto", 3) is SupernodalFactorizations
    assert factorization_backend("auto", 2) is Factorizations
    with pytest.raises(ParameterError, match="factorization"):
        factorization_backend("lu", 3)
    net = random_network(3, seed=2)
    results = {}
    for name in ("qdldl", "cholmod"):
        before = tally().snapshot()
        x, iterations, _, stop = polish_bonds(net, net.positions, net.box, ftol=1e-10,
                                              maxiter=500, factorization=name)
        after = tally().snapshot()
        assert "gtol" in stop
        assert after["attempts"] == before["attempts"] + 1
        assert after["newton_iterations"] - before["newton_iterations"] == iterations
        assert after["factorizations"] - before["factorizations"] >= iterations
        assert after["factor_seconds"] >= before["factor_seconds"]
        results[name] = x
    np.testing.assert_allclose(results["cholmod"], results["qdldl"], atol=1e-9)
