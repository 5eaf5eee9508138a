"""Trust-region Newton minimization with the exact sparse Hessian (More-Sorensen shifts).

:func:`newton_polish` minimizes any energy given as ``fun``, ``hess`` and ``change`` closures
(:func:`lmpfiber.physics.energy.bond_objective`) on flat positions.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .factorization import Factorizations, ShiftedHessian

#: Trust radius bounds of the Newton polish, in units of its initial radius.
_RADIUS_MIN, _RADIUS_MAX = 1e-14, 10.0
#: Shift (More-Sorensen) iterations per trust-region step.
_SHIFT_ITERATIONS = 10
#: Step halvings of the negative-curvature search.
_NC_HALVINGS = 20
#: Shortest accepted trust-region step, in units of the radius, above the smallest positive
#: definite shift (0.5 made the W = 70 valley descent 28 % slower per iteration; 0.7 and 0.9
#: progress as the exact fit does: docs/notes/quartic-valley-w70-2026-12-15.md).
_STEP_SHORT = 0.7
#: Largest first-order correction of a trust-region step in the shift, relative to the step.
_EXTRAPOLATE = 1.0
#: Iterations over which :func:`newton_polish` measures its pace for the ``stall`` test.
STALL_WINDOW = 50
#: A factorization backend of :class:`ShiftedHessian` (qdldl's or CHOLMOD's).
Backend = type[Factorizations]


def newton_polish(x: np.ndarray, fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
                  hess: Callable[[np.ndarray], sp.spmatrix],
                  change: Callable[[np.ndarray, np.ndarray], tuple[float, float]], *,
                  dim: int, gtol: float, maxiter: int, shift_floor: float, radius: float,
                  order_norm: float = np.inf, stall: float | None = None,
                  backend: Backend = Factorizations) -> tuple[np.ndarray, int, int, str]:
    """Trust-region Newton minimization to ||g|| < gtol; returns (x, iterations, evaluations,
    stop). ``order_norm``: the norm of the test, inf (the largest component) or 2.

    x is flat (N*dim,); ``fun(x) -> (E, g)``, ``hess(x)`` the sparse Hessian and
    ``change(x, step) -> (dE, round-off)`` the energy change of a step. The step solves
    (H + s I) p = -g (:func:`trust_region_step`), the shift s >= shift_floor making H + s I
    positive definite and |p| about the trust radius (More-Sorensen, Nocedal & Wright
    Alg. 4.3); the floor regularizes the floppy modes, and uniform translations are projected
    out of p. The radius starts at ``radius`` and follows the ratio of actual to predicted
    energy change. Within energy round-off a step is accepted when it lowers |g|; if it does
    not and H has a negative eigenvalue (a saddle), the lowest eigenvector is followed
    downhill instead. ``stall`` (> 0, None: off): end "stalled" by :func:`stalled`; ``backend``
    the factorizations of H + s I (:class:`ShiftedHessian`)."""
    e0, g = fun(x)
    delta, iterations, evaluations, h, shift = radius, 0, 1, None, None
    dropped = [0.0]  # energy lowered by the first k iterations, k = 0, 1, ...
    lowest, lowest_at = np.inf, 0  # lowest force norm so far and its iteration
    while True:
        norm = float(np.linalg.norm(g, ord=order_norm))
        if norm < gtol:
            return x, iterations, evaluations, ("max force < gtol" if order_norm == np.inf
                                                else f"force {order_norm:g}-norm < gtol")
        if iterations >= maxiter:
            return x, iterations, evaluations, "max iterations"
        if delta < _RADIUS_MIN * radius:
            return x, iterations, evaluations, "trust region collapsed"
        if norm < lowest:
            lowest, lowest_at = norm, iterations
        if stall is not None and stalled(dropped, abs(e0 - dropped[-1]), maxiter - iterations,
                                          iterations - lowest_at, stall):
            return x, iterations, evaluations, "stalled"
        iterations += 1
        if h is None:
            h = ShiftedHessian(hess(x), shift_floor, backend)
        step, shift = trust_region_step(h, g, delta, dim, shift)
        size = float(np.linalg.norm(step))
        predicted = _model(h.matrix, g, step)
        g_new = fun(x + step)[1]
        de, tol = change(x, step)
        evaluations += 1
        in_noise, accept, rho = _judge(de, tol, predicted, g_new, g)
        delta = _new_radius(rho, size, delta, radius)
        dropped.append(dropped[-1])
        if accept:
            x, g, h = x + step, g_new, None
            dropped[-1] -= de
        elif in_noise and h.positive_definite()[0] > shift_floor:
            x_nc, g_nc, n_eval, de = _follow_negative_curvature(x, g, h, fun, change, dim,
                                                                radius)
            evaluations += n_eval
            if x_nc is not None:
                x, g, h, delta = x_nc, g_nc, None, radius
                dropped[-1] -= de
                lowest_at = iterations  # a way down found: the pace starts again


def _judge(de: float, tol: float, predicted: float, g_new: np.ndarray, g: np.ndarray
           ) -> tuple[bool, bool, float]:
    """(in round-off, accepted, ratio rho of actual to predicted change) of a step whose
    energy change is ``de`` (round-off ``tol``) against the model's ``predicted``: within
    round-off (or a model that predicts no decrease) a step is judged by the force norm."""
    in_noise = abs(de) <= tol or predicted >= 0.0
    if in_noise:
        accept = bool(np.linalg.norm(g_new) < np.linalg.norm(g))
        return in_noise, accept, 1.0 if accept else 0.0
    rho = de / predicted
    return in_noise, rho > 0.1, rho


def _new_radius(rho: float, size: float, delta: float, radius: float) -> float:
    """The trust radius after a step of length ``size`` with ratio ``rho``: a quarter of the
    shorter of step and radius when rho < 0.25, doubled (up to ``_RADIUS_MAX`` radius) when
    rho > 0.75 and the step reached 0.9 of it (0.7: 46 % more factorizations)."""
    if rho < 0.25:
        return 0.25 * min(size, delta)
    if rho > 0.75 and size > 0.9 * delta:
        return min(2.0 * delta, _RADIUS_MAX * radius)
    return delta


def stalled(dropped: list[float], energy: float, left: int, since_lowest: int,
             gain: float) -> bool:
    """The ``stall`` test of :func:`newton_polish`: true once the iterations ``left`` (at
    least ``STALL_WINDOW``) would, at the pace of the last ``STALL_WINDOW``, lower E by less
    than ``gain`` x |E| while the force norm has not reached a new low in them; so only
    after 2 ``STALL_WINDOW`` iterations, and near a rigid minimum, where the energy condition
    holds, a converging run is kept by its new force lows. ``dropped``: the energy lowered
    after each iteration so far, ``energy`` |E| now, ``since_lowest`` the iterations since
    the force norm's lowest value."""
    w = STALL_WINDOW
    if len(dropped) <= w or left < w or since_lowest < w:
        return False
    return (dropped[-1] - dropped[-1 - w]) / w * left < gain * energy


def trust_region_step(h: ShiftedHessian, g: np.ndarray, delta: float, dim: int,
                       hint: float | None = None) -> tuple[np.ndarray, float]:
    """(step, shift): step p(s) = -(H + s I)^-1 g with H + s I positive definite and |step|
    within [0.7, 1.1] delta (shorter only at the smallest positive definite shift). The search
    starts at ``hint`` (the previous step's shift, raised if need be:
    :meth:`ShiftedHessian.start`), else at the smallest positive definite shift; Newton's
    method on 1/|p(s)| = 1/delta corrects s.
    A correction s -> s' is first taken to first order, p(s) - (s' - s) (H + s I)^-1 p(s), from
    the factorization at hand, when that term is not longer than p(s) (``_EXTRAPOLATE``); only
    when the result misses the window or lowers the quadratic model by less than half the
    Cauchy step's decrease is H + s' I factored. The shift returned is the one aimed at: after
    a correction downwards it may lie below the positive definite range, and
    :meth:`ShiftedHessian.start` then raises it."""
    shift, solve = h.start(hint)
    step = _drop_translation(-solve(g), dim)
    for _ in range(_SHIFT_ITERATIONS):
        size = float(np.linalg.norm(step))
        if size <= 1.1 * delta and (size >= _STEP_SHORT * delta or h.smallest(shift)):
            break
        # Newton step on 1/|p(s)| = 1/delta: from the left it stays positive definite
        q = solve(step)
        new = shift + size ** 2 / float(step @ q) * (size - delta) / delta
        # first order in the shift (dp/ds = -q), no factorization, when the correction is
        # not larger than the step (the guess solves the shifted system up to
        # (new - shift)^2 q) and the guess lowers the model by at least half the Cauchy
        # step's decrease at its length
        more = None
        if new >= h.shift_floor:
            if abs(new - shift) * np.linalg.norm(q) <= _EXTRAPOLATE * size:
                guess = _drop_translation(step + (shift - new) * q, dim)
                length = float(np.linalg.norm(guess))
                if (_STEP_SHORT * delta <= length <= 1.1 * delta
                        and _model(h.matrix, g, guess) <= 0.5 * _cauchy(h.matrix, g, length)):
                    return guess, new
            more = h.factor(new)
        if more is None:
            if size > delta:  # round-off; fall back to a gradient-like step of length delta
                return -delta * _drop_translation(g, dim) / np.linalg.norm(g), shift
            new, more = h.positive_definite()  # below the hint: from the smallest shift
        shift, solve = new, more
        step = _drop_translation(-solve(g), dim)
    return step, shift


def _model(h: sp.spmatrix, g: np.ndarray, p: np.ndarray) -> float:
    """Quadratic model change g.p + p.H.p / 2 of a step p."""
    return float(g @ p + 0.5 * p @ (h @ p))


def _cauchy(h: sp.spmatrix, g: np.ndarray, length: float) -> float:
    """Model change of the Cauchy step: the model's minimum along -g within ``length``."""
    norm = float(np.linalg.norm(g))
    curvature = float(g @ (h @ g))
    t = length / norm
    if curvature > 0.0:
        t = min(t, norm ** 2 / curvature)
    return -t * norm ** 2 + 0.5 * t ** 2 * curvature


def _drop_translation(step: np.ndarray, dim: int) -> np.ndarray:
    """Step (flat) with its uniform-translation part removed."""
    step = step.reshape(-1, dim)
    return (step - step.mean(axis=0)).ravel()


def _follow_negative_curvature(x: np.ndarray, g: np.ndarray, h: ShiftedHessian,
                               fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
                               change: Callable[[np.ndarray, np.ndarray], tuple[float, float]],
                               dim: int, max_move: float):
    """Backtracking search along the lowest eigenvector of H, downhill, first node move
    ``max_move``: (x, g, evaluations, energy change) of the first point lowering E by more
    than the round-off of the change, or (None, None, evaluations, 0)."""
    shift, solve = h.positive_definite()
    n = h.matrix.shape[0]
    v0 = np.random.default_rng(0).standard_normal(n)
    _, vec = spla.eigsh(h.matrix, k=1, sigma=-shift, which="LM", v0=v0,
                        OPinv=spla.LinearOperator((n, n), matvec=solve, dtype=float))
    v = _drop_translation(vec[:, 0], dim)
    v *= -np.sign(v @ g) or 1.0
    alpha = max_move / np.abs(v).max()
    for evaluations in range(1, _NC_HALVINGS + 1):
        de, tol = change(x, alpha * v)
        if de < -tol:
            return x + alpha * v, fun(x + alpha * v)[1], evaluations + 1, de
        alpha /= 2.0
    return None, None, evaluations, 0.0
