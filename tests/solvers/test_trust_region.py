"""The production trust-region Newton (newton_polish): convergence, saddles, stall rule, step."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize as so
import scipy.sparse as sp

from lmpfiber import Box, Network
from lmpfiber.physics.energy import (
    energy,
    energy_and_gradient,
    energy_change,
    gradient,
    hessian,
)
from lmpfiber.solvers import newton_polish

SQRT3 = np.sqrt(3.0)
VOIGT_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (0, 2): 4, (1, 2): 5}
from networks import args_of, diluted_lattice, random_network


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
    from lmpfiber.solvers.trust_region import STALL_WINDOW as w
    from lmpfiber.solvers.trust_region import stalled
    steady = list(np.arange(2 * w + 1) * 1e-3)  # 1e-3 per iteration
    assert not stalled(steady, 1.0, 500, w, 1e-3)
    assert stalled(steady, 1.0, 500, w, 1.0)  # 500 left at 1e-3 / iteration: 0.5 < 1.0
    assert not stalled(steady, 1.0, 500, w - 1, 1.0)  # a new force low in the window
    assert not stalled(steady, 1.0, w - 1, w, 1.0)  # fewer iterations left than a window
    assert not stalled(steady[: w], 1.0, 500, w, 1.0)  # not a window of history yet
    flat = steady + [steady[-1]] * w  # no drop in the last window
    assert stalled(flat, 1e-30, w, w, 1e-3)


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
    _, fit_shift = trust_region.trust_region_step(shifted, g, delta, 2)
    start = {None: None, "below": -0.5 * eigenvalues.min(), "fit": fit_shift,
             "above": 1e3}[hint]
    if hint != "fit":  # a new Hessian: nothing known about it
        shifted = factorization.ShiftedHessian(h, 1e-9)
    calls = []
    factor = shifted._factor
    shifted._factor = lambda s: calls.append(s) or factor(s)
    step, shift = trust_region.trust_region_step(shifted, g, delta, 2, start)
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
    step, shift = trust_region.trust_region_step(shifted, g, delta, 1, hint)
    assert np.linalg.norm(step) <= 1.1 * delta
    model, cauchy = _model_and_cauchy(h, g, step)
    assert model <= 0.5 * cauchy < 0
    again, _ = factorization.ShiftedHessian(sp.csr_matrix(h), 1e-9).start(shift)
    assert again > 1.0
