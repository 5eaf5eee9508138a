"""Checks of the scipy reference: analytic lattice modulus, finite differences, invariances."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize as so
import scipy.sparse as sp

from lmpfiber import Box, Network, ParameterError
from lmpfiber.engines.reference import ReferenceShear, objective
from lmpfiber.physics.energy import (energy, energy_and_gradient, energy_change, gradient, hessian,
                                     stress)
from lmpfiber.solvers import newton_polish
from lmpfiber.protocol.quasistatic import sweep

SQRT3 = np.sqrt(3.0)
VOIGT_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (0, 2): 4, (1, 2): 5}


def triangular_lattice(W: int) -> Network:
    """Full periodic triangular lattice, W x W nodes, spacing 1: x = i + (j%2)/2, y = j sqrt3/2."""
    i, j = (a.ravel() for a in np.meshgrid(np.arange(W), np.arange(W), indexing="ij"))
    odd = j % 2

    def node(a, b):
        return (a % W) * W + b % W

    pos = np.stack([i + odd / 2.0, j * SQRT3 / 2.0], axis=1)
    bonds = np.concatenate([np.stack([node(i, j), node(i + 1, j)], 1),
                            np.stack([node(i, j), node(i - 1 + odd, j + 1)], 1),
                            np.stack([node(i, j), node(i + odd, j + 1)], 1)])
    return Network(pos, Box((W, W * SQRT3 / 2.0)), bonds, np.ones(len(bonds)))


def random_network(dim: int, seed: int = 0) -> Network:
    """Random nodes in a tilted box, bonds between near neighbours, rest lengths off by +-20 %
    (so the network is prestressed, with bonds in tension and in compression)."""
    rng = np.random.default_rng(seed)
    if dim == 2:
        box, n, cutoff = Box((5.0, 4.5), (0.7, 0.0, 0.0)), 30, 1.5
    else:
        box, n, cutoff = Box((4.0, 3.8, 4.2), (0.3, 0.7, -0.4)), 40, 1.4
    pos = rng.random((n, dim)) @ box.matrix.T
    i, j = np.triu_indices(n, 1)
    length = np.linalg.norm(box.minimum_image(pos[j] - pos[i]), axis=1)
    keep = length < cutoff
    rest = length[keep] * rng.uniform(0.8, 1.2, keep.sum())
    return Network(pos, box, np.stack([i[keep], j[keep]], 1), rest)


def diluted_lattice(W: int, keep_fraction: float, seed: int) -> Network:
    net = triangular_lattice(W)
    keep = np.random.default_rng(seed).random(net.n_bonds) < keep_fraction
    return net.subset(keep)


def args_of(net: Network) -> tuple:
    return net.box, net.bonds, net.rest_lengths


def deformed(positions: np.ndarray, box: Box, a: int, b: int, eps: float) -> tuple[np.ndarray, Box]:
    """Affine deformation F = 1 + eps e_a e_b^T (a <= b) of positions and cell (origin 0)."""
    f = np.eye(box.dim)
    f[a, b] += eps
    h = f @ box.matrix
    tilts = (h[0, 1], 0.0, 0.0) if box.dim == 2 else (h[0, 1], h[0, 2], h[1, 2])
    return positions @ f.T, Box(tuple(np.diag(h)), tilts)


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


# -- engine -------------------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [1.0, 2.0])
def test_triangular_lattice_shear_modulus(mu):
    """Full triangular lattice: G = sqrt(3)/4 mu/l0, from sigma/gamma and from the slope."""
    expected = SQRT3 / 4.0 * mu
    engine = ReferenceShear(triangular_lattice(8), mu=mu)
    table = sweep(engine, [1e-6, 2e-6])
    assert table["converged"].all()
    assert table["energy"].iloc[0] == pytest.approx(0.0, abs=1e-28)
    sigma = table["sigma_xy"].to_numpy()
    assert sigma[1] / 1e-6 == pytest.approx(expected, rel=1e-6)
    assert (sigma[2] - sigma[1]) / 1e-6 == pytest.approx(expected, rel=1e-6)
    assert table["K"].iloc[1] == pytest.approx(expected, rel=1e-6)


def test_affine_step_of_full_lattice():
    net = triangular_lattice(6)
    engine = ReferenceShear(net)
    result = engine.step_to(0.01)
    affine = net.positions.copy()
    affine[:, 0] += 0.01 * net.positions[:, 1]
    np.testing.assert_allclose(engine.positions(), affine, rtol=0, atol=1e-9)
    assert result.converged and result.fmax < 1e-12
    assert result.fnorm >= result.fmax


def test_strain_is_unwrapped_and_tilt_wrapped():
    net = triangular_lattice(6)
    lx, ly = net.box.lengths
    engine = ReferenceShear(net)
    result = engine.step_to(0.7)  # tilt 0.7 Ly > Lx/2: one box period is subtracted
    assert engine.gamma == 0.7
    assert engine.box.shear_tilt == pytest.approx(0.7 * ly - lx, rel=1e-14)
    unwrapped = net.box.with_shear_tilt(0.7 * ly)
    assert result.energy == pytest.approx(
        energy(engine.positions(), unwrapped, net.bonds, net.rest_lengths), rel=1e-12)
    assert result.energy > 0.1 and result.converged


@pytest.mark.parametrize("dim", [2, 3])
def test_relax_prestressed_network(dim):
    net = random_network(dim)
    engine = ReferenceShear(net, mu=1.7)
    e0 = energy(net.positions, *args_of(net), 1.7)
    result = engine.step_to(0.03)
    assert result.converged and result.fmax < 1e-12 and result.stop == "max force < gtol"
    assert 0.0 < result.energy < e0
    assert engine.box.shear_tilt == pytest.approx(net.box.shear_tilt
                                                  + 0.03 * net.box.gradient_length, rel=1e-14)
    assert result.stress == stress(engine.positions(), engine.box, net.bonds, net.rest_lengths,
                                   1.7)
    assert result.iterations > 0 and result.evaluations >= result.iterations


@pytest.mark.parametrize("dim", [2, 3])
def test_loosened_relaxation_stops_at_the_loosened_tolerance(dim):
    engine = ReferenceShear(random_network(dim), mu=1.7)
    loose = engine.step_to(0.03, loosen=1e6)
    assert loose.converged and 1e-12 <= loose.fmax < 1e-6
    tight = engine.relax()  # the engine's own tolerance again
    assert tight.converged and tight.fmax < 1e-12
    for bad in (0.5, float("inf")):
        with pytest.raises(ParameterError, match="^loosen:"):
            engine.relax(bad)


def test_floppy_network_relaxes_to_zero_energy():
    net = diluted_lattice(8, 0.5, seed=3)
    assert net.z < 3.5
    result = ReferenceShear(net).step_to(0.05)
    assert result.converged
    assert result.energy < 1e-20
    assert np.abs(result.stress).max() < 1e-12


def test_save_restore_round_trip():
    net = random_network(2, seed=1)
    engine = ReferenceShear(net)
    first = engine.step_to(0.02)
    state = engine.save_state()
    engine.step_to(0.05)
    engine.restore_state(state)
    assert engine.gamma == 0.02
    np.testing.assert_array_equal(engine.positions(), state.positions)
    again = engine.relax()
    assert again.energy == pytest.approx(first.energy, rel=1e-12)
    np.testing.assert_allclose(again.stress, first.stress, rtol=0, atol=1e-13)
    assert engine.step_to(0.05).converged


@pytest.mark.parametrize("kwargs", [{"gtol": 0.0}, {"mu": -1.0}, {"maxiter": 0},
                                    {"newton_maxiter": 1.5}])
def test_invalid_parameters(kwargs):
    with pytest.raises(ParameterError):
        ReferenceShear(triangular_lattice(4), **kwargs)


def polish(net: Network, x0: np.ndarray, mu: float = 1.0, *, maxiter: int = 500,
           stall: float | None = None):
    """:func:`newton_polish` on a network at fixed box, from positions x0."""
    shape = x0.shape

    def fun(x):
        e, g = energy_and_gradient(x.reshape(shape), *args_of(net), mu)
        return e, g.ravel()

    def change(x, step):
        return energy_change(x.reshape(shape), *args_of(net), step.reshape(shape), mu)

    return newton_polish(x0.ravel(), fun, lambda x: hessian(x.reshape(shape), *args_of(net), mu),
                         change, dim=net.dim, gtol=1e-12, maxiter=maxiter, shift_floor=1e-12,
                         radius=0.1, stall=stall)


@pytest.mark.parametrize("dim", [2, 3])
def test_newton_polish_from_unrelaxed_prestressed_network(dim):
    net = random_network(dim, seed=2)
    x, iterations, evaluations, stop = polish(net, net.positions, mu=1.7)
    assert stop == "max force < gtol" and 0 < iterations <= evaluations
    assert np.abs(gradient(x.reshape(net.positions.shape), *args_of(net), 1.7)).max() < 1e-12
    assert energy(x.reshape(net.positions.shape), *args_of(net), 1.7) < \
        energy(net.positions, *args_of(net), 1.7)


def test_newton_polish_leaves_a_saddle():
    """A straight chain compressed by 10 % is a saddle (it buckles, E -> 0); start next to it."""
    n = 8
    pos = np.stack([np.arange(n, dtype=float), np.zeros(n)], 1)
    pos[:, 1] += 1e-9 * np.random.default_rng(0).standard_normal(n)
    bonds = np.stack([np.arange(n), (np.arange(n) + 1) % n], 1)
    net = Network(pos, Box((float(n), float(n))), bonds, np.full(n, 1.1))
    assert np.linalg.eigvalsh(hessian(pos, *args_of(net)).toarray()).min() < -0.05
    x, _, _, stop = polish(net, pos)
    assert stop == "max force < gtol"
    assert energy(x.reshape(pos.shape), *args_of(net)) < 1e-20


def test_stall_test_reads_the_pace_of_its_last_window():
    """Stalled: the iterations left at the last window's pace lower E by less than gain x |E|,
    and the force norm has not reached a new low in that window."""
    from lmpfiber.solvers.trust_region import STALL_WINDOW as w, _stalled
    steady = list(np.arange(2 * w + 1) * 1e-3)  # 1e-3 per iteration
    assert not _stalled(steady, 1.0, 500, w, 1e-3)
    assert _stalled(steady, 1.0, 500, w, 1.0)  # 500 left at 1e-3 / iteration: 0.5 < 1.0
    assert not _stalled(steady, 1.0, 500, w - 1, 1.0)  # a new force low in the window
    assert not _stalled(steady, 1.0, w - 1, w, 1.0)  # fewer iterations left than a window
    assert not _stalled(steady[: w], 1.0, 500, w, 1.0)  # not a window of history yet
    flat = steady + [steady[-1]] * w  # no drop in the last window
    assert _stalled(flat, 1e-30, w, w, 1e-3)


def _tilted_trough(c: float):
    """Two nodes in 2D, E = c dx + dy^2 / 2 for d = r_1 - r_0: no minimum, a constant pace."""
    def fun(x):
        d = x[2:] - x[:2]
        g = np.array([-c, -d[1], c, d[1]])
        return c * d[0] + 0.5 * d[1] ** 2, g

    def hess(x):
        return sp.csr_matrix(np.array([[0, 0, 0, 0], [0, 1, 0, -1], [0, 0, 0, 0], [0, -1, 0, 1.0]]))

    def change(x, step):
        d, s = x[2:] - x[:2], step[2:] - step[:2]
        return c * s[0] + 0.5 * s[1] * (2 * d[1] + s[1]), 1e-15 * abs(fun(x)[0])

    return fun, hess, change


def test_newton_polish_stops_when_stalled_and_not_before():
    """On a trough with a constant pace the polish runs to maxiter without ``stall`` and stops
    "stalled" with a gain the rest of the budget cannot reach; so does a diluted lattice that
    does not converge in 1000 iterations. One that converges in ~700 is the same with and
    without ``stall`` while it reaches new force lows; where its force norm rests for a
    window first (the iterations depend on the BLAS: on one machine 703 iterations, the same
    with ``stall``; on another 670, stalled at 603), the cut comes after two windows."""
    from lmpfiber.solvers.trust_region import STALL_WINDOW
    fun, hess, change = _tilted_trough(1e-3)
    x0 = np.array([0.0, 0.0, 1e3, 0.5])
    options = dict(dim=2, gtol=1e-14, maxiter=400, shift_floor=1e-12, radius=0.1)
    x, iterations, _, stop = newton_polish(x0, fun, hess, change, **options)
    assert (iterations, stop) == (400, "max iterations")
    x, iterations, _, stop = newton_polish(x0, fun, hess, change, stall=1.0, **options)
    assert stop == "stalled" and STALL_WINDOW < iterations < 400 and fun(x)[0] < fun(x0)[0]

    def perturbed(W, keep, seed):
        net = diluted_lattice(W, keep, seed)
        return net, net.positions + 0.2 * np.random.default_rng(seed).standard_normal(
            net.positions.shape)

    net, x0 = perturbed(8, 0.7, 0)
    assert polish(net, x0, maxiter=1000)[1:] == (1000, 1001, "max iterations")
    x, iterations, _, stop = polish(net, x0, maxiter=1000, stall=1e-3)
    assert stop == "stalled" and 2 * STALL_WINDOW <= iterations < 1000
    net, x0 = perturbed(10, 0.65, 2)
    plain = polish(net, x0, maxiter=2000)
    stalled = polish(net, x0, maxiter=2000, stall=1e-3)
    assert plain[3] == "max force < gtol" and 4 * STALL_WINDOW < plain[1] < 1000
    if stalled[3] == "stalled":
        assert 2 * STALL_WINDOW <= stalled[1] < plain[1]
    else:
        assert stalled[1:] == plain[1:] and np.array_equal(stalled[0], plain[0])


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


def test_shifted_hessian_of_other_patterns_duplicates_and_zero_pivots():
    """Matrices of the same size but another pattern get their own analysis, alternating
    correctly; duplicate CSR entries are summed; a first factorization meeting a zero pivot
    (qdldl's analysis raises) is analysed on a safe matrix and then reports no positive
    definiteness, the next shift is factored."""
    from lmpfiber.solvers import factorization, trust_region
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
    factorization.Factorizations._cache.last = None  # a fresh analysis, of a matrix with a zero pivot
    swap = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    shifted = factorization.ShiftedHessian(swap, 1e-6)
    assert shifted.factor(0.0) is None
    np.testing.assert_allclose(shifted.factor(2.0)(np.array([1.0, 2.0])),
                               np.linalg.solve([[2.0, 1.0], [1.0, 2.0]], [1.0, 2.0]), rtol=1e-12)


def _model_and_cauchy(h: np.ndarray, g: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """Model change g.p + p.H.p/2 of p, and that of the Cauchy step of the same length."""
    t = np.linalg.norm(p) / np.linalg.norm(g)
    if g @ h @ g > 0:
        t = min(t, (g @ g) / (g @ h @ g))
    return g @ p + 0.5 * p @ h @ p, -t * (g @ g) + 0.5 * t ** 2 * (g @ h @ g)


@pytest.mark.parametrize("hint", [None, "below", "fit", "above"])
def test_trust_region_step_from_a_hint(hint):
    """The step for a trust radius: |step| in [0.7, 1.1] delta, the shift handed on starting
    the next step at a positive definite one, the model lowered by at least half the Cauchy
    decrease, and the step the exact trust-region step for its length (-(H + s' I)^-1 g with
    |p| = |step|): exactly when it was factored, to first order (1.8 % here; a wrong or missing correction is 5 % or
    more off) when it was corrected from a factorization. A hint that fits (the shift of the
    last step) costs at most one factorization; one below the positive definite range or far
    above is factored first."""
    from lmpfiber.solvers import factorization, trust_region
    n = 8  # a compressed chain, bent a little (a saddle, as above)
    pos = np.stack([np.arange(n, dtype=float), np.zeros(n)], 1)
    pos += 0.05 * np.random.default_rng(3).standard_normal(pos.shape)
    ring = np.stack([np.arange(n), (np.arange(n) + 1) % n], 1)
    net = Network(pos, Box((float(n), float(n))), ring, np.full(n, 1.1))
    h = hessian(pos, *args_of(net))
    g = gradient(pos, *args_of(net)).ravel()
    dense = h.toarray()
    eigenvalues = np.linalg.eigvalsh(dense)
    assert eigenvalues.min() < -0.01
    delta = 0.05
    shifted = factorization.ShiftedHessian(h, 1e-9)
    _, fit_shift = trust_region._trust_region_step(shifted, g, delta, 2)
    start = {None: None, "below": -0.5 * eigenvalues.min(), "fit": fit_shift,
             "above": 1e3}[hint]
    if hint != "fit":  # a new Hessian: nothing known about it
        shifted = factorization.ShiftedHessian(h, 1e-9)
    calls = []
    factor = shifted._factor
    shifted._factor = lambda s: calls.append(s) or factor(s)
    step, shift = trust_region._trust_region_step(shifted, g, delta, 2, start)
    size = np.linalg.norm(step)
    assert 0.7 * delta <= size <= 1.1 * delta
    assert eigenvalues.min() + factorization.ShiftedHessian(h, 1e-9).start(shift)[0] > 0
    model, cauchy = _model_and_cauchy(dense, g, step)
    assert model <= 0.5 * cauchy < 0

    def solve(s):
        p = -np.linalg.solve(dense + s * np.eye(len(g)), g).reshape(-1, 2)
        return (p - p.mean(axis=0)).ravel()
    exact = solve(so.brentq(lambda s: np.linalg.norm(solve(s)) - size,
                            -eigenvalues.min() + 1e-9, 1e6, xtol=1e-14))
    error = np.linalg.norm(step - exact) / size
    assert error <= 1e-7 if np.allclose(step, solve(shift), rtol=1e-8, atol=1e-12) \
        else error <= 0.03
    if hint is None:  # from the smallest positive definite shift, corrected upwards to first
        assert shift not in calls  # order: no factorization at the shift returned
    if hint == "fit":  # factored at most once, at the hint (not if the last factorization)
        assert calls in ([], [fit_shift])
    if hint in ("below", "above"):
        assert calls[0] == start


@pytest.mark.parametrize("hint", [None, 1.2, 5.0, 100.0])
def test_trust_region_step_hard_case(hint):
    """Lowest eigenvalue -1 with g almost orthogonal to its eigenvector (the hard case of the
    trust-region subproblem): from any hint the step is inside the radius and lowers the model
    by at least half the Cauchy decrease; the shift handed on (from a correction downwards it
    may be below the positive definite range) starts the next step at a positive definite
    shift."""
    from lmpfiber.solvers import factorization, trust_region
    rng = np.random.default_rng(0)
    n = 5  # dim 1: the uniform vector is the translation, a zero mode of H
    q, _ = np.linalg.qr(np.column_stack([np.ones(n), rng.standard_normal((n, n - 1))]))
    h = q[:, 1:] @ np.diag([-1.0, 0.5, 1.0, 2.0]) @ q[:, 1:].T
    g = q[:, 1:] @ np.array([1e-6, 0.3, 0.2, 0.1])
    delta = 0.3
    shifted = factorization.ShiftedHessian(sp.csr_matrix(h), 1e-9)
    step, shift = trust_region._trust_region_step(shifted, g, delta, 1, hint)
    assert np.linalg.norm(step) <= 1.1 * delta
    model, cauchy = _model_and_cauchy(h, g, step)
    assert model <= 0.5 * cauchy < 0
    again, _ = factorization.ShiftedHessian(sp.csr_matrix(h), 1e-9).start(shift)
    assert again > 1.0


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


def test_objective_change_with_bending_matches_the_difference_of_totals():
    """``objective(...)``'s change on a network with bending terms: the bond part exact, the
    bending part a difference, both within the returned round-off of fun(x + p) - fun(x)."""
    rng = np.random.default_rng(5)
    net = random_network(2, seed=5)
    triplets = np.array([[i, j, k] for i, j, k in rng.integers(0, net.n_nodes, (20, 3))
                         if len({i, j, k}) == 3])
    k = rng.uniform(0.5, 2.0, len(triplets))
    fun, _, change = objective(net, net.box, 1.3, (net.box, triplets, k))
    x = net.positions.ravel()
    step = 1e-3 * rng.standard_normal(x.shape)
    de, tol = change(x, step)
    exact = fun(x + step)[0] - fun(x)[0]
    assert abs(de - exact) <= tol < 1e-6 * abs(exact)
    bonds_only = objective(net, net.box, 1.3)[2](x, step)[0]
    assert abs(de - bonds_only) > 1e-6 * abs(de)  # the bending part is in
