"""gamma_c as the fold of the floppy branch: continuation on the constraint manifold, then Newton
on the bordered (Moore-Spence) fold system.

Below gamma_c a central-force network is floppy: its relaxed states lie on the manifold S of
states with every bond at its rest length, F(x, gamma) = 0 (:mod:`.constraints`). Sheared
quasi-statically, a floppy state moves along S; the branch ends where S has no state at a
larger strain nearby: a critical point of gamma on S. There the rigidity matrix R has a state
of self-stress s (R^T s = 0) that carries shear stress (s . dl/dgamma != 0); it is the
Lagrange condition of maximizing s gamma (s = the direction) subject to F = 0, so the fold
(x*, gamma*, s) solves

    F(x, gamma) = 0,   R^T s = 0,   a . s = direction        (a = dl/dgamma, Nb + N dim + 1)

Just above gamma* the network is rigid with bond tensions ~ s (gamma - gamma*) and, to first
order, K_c = 1 / (V sum_b s_b^2 l0_b / mu) (:func:`fold_modulus`).

* :func:`continue_branch`: from a floppy state, predictor-corrector continuation in gamma with
  the minimum-norm tangent (the non-affine velocity of least norm that keeps every bond at
  rest length: the quasi-static limit of overdamped motion) and minimum-norm Gauss-Newton
  corrections, the step adapted to the corrector; it stops near the fold, where the tangent
  grows as 1 / sqrt(gamma* - gamma) and the steps shrink.
* :func:`newton_fold`: Newton on the fold system, with the Hessian of s . F and the
  augmented-Lagrangian term rho (A^T K A) in the first block so that the symmetric system is
  quasi-definite and factored by qdldl (the shifts delta regularize the translations and
  the self-stresses the network has below gamma_c); quadratic convergence to (x*, gamma*, s).
  The inertia of the factorization says whether s stabilizes every floppy mode (prestress
  stability: the fold is a maximum of the strain on S, not a saddle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import ConvergenceError
from .constraints import BondConstraints, Factor, MinimumNorm, UpperPattern, affine


@dataclass(frozen=True)
class FoldSettings:
    """Tolerances and steps of the fold search (lengths in units of the rest lengths).

    tol         a state is on S when every |l - l0| <= tol (length)
    path_tol    the same for the states along the continuation (length)
    start_tol   a start with some |l - l0| > start_tol is not floppy (length)
    step        first strain step of the continuation
    min_step    the continuation hands over to Newton below this step (strain)
    corrections Gauss-Newton corrections allowed per continuation step
    max_steps   continuation steps before giving up
    newton      Newton iterations on the fold system
    newton_tol  its tolerance on max |l - l0| (length), max |R^T s| / max |s| and a . s
    retries     continuations closer to the fold after a failed Newton
    escapes     saddles passed (folds that are not prestress stable)
    prox        damping of the fold system's displacement rows, relative to rho
    """

    tol: float = 1e-12
    path_tol: float = 1e-10
    start_tol: float = 1e-6
    step: float = 1e-3
    min_step: float = 1e-9
    corrections: int = 10
    max_steps: int = 2000
    newton: int = 60
    newton_tol: float = 1e-9
    retries: int = 2
    escapes: int = 5
    prox: float = 1e-6


@dataclass(frozen=True)
class Branch:
    """Where a continuation stopped: flat positions ``x`` at strain ``gamma`` (on S), the
    approximate self-stress ``stress`` there (normalized a . s = direction), the norm of the
    last tangent, the steps taken and the factorizations made."""

    x: np.ndarray
    gamma: float
    stress: np.ndarray
    tangent: float
    steps: int
    factorizations: int


def project(c: BondConstraints, solver: MinimumNorm, x: np.ndarray, gamma: float,
            tol: float, corrections: int, rate: float = 0.5) -> tuple[np.ndarray, bool, int]:
    """Minimum-norm Gauss-Newton onto S at fixed ``gamma``: (x, converged, corrections made).
    Fails when the residual does not fall at least ``rate`` x per correction."""
    last = np.inf
    for k in range(corrections + 1):
        r, length = c.geometry(x, gamma)
        f = length - c.rest
        worst = float(np.abs(f).max(initial=0.0))
        if worst <= tol:
            return x, True, k
        if k == corrections or worst > rate * last or not np.isfinite(worst):
            return x, False, k
        last = worst
        solver.at(r, length)
        x = x - solver.solve(f)
    return x, False, corrections


def continue_branch(c: BondConstraints, x: np.ndarray, gamma: float, direction: int,
                    settings: FoldSettings = FoldSettings()) -> Branch:
    """Continue the floppy state (x, gamma) along S in the shear ``direction`` until the steps
    fall below ``settings.min_step`` (near the fold) or ``settings.max_steps`` are taken; a
    start too close to the fold for Gauss-Newton is returned as it is."""
    solver = MinimumNorm(c)
    s = settings
    x = np.asarray(x, dtype=float).ravel()
    worst = float(np.abs(c.residual(x, gamma)).max(initial=0.0))
    if not worst <= s.start_tol:
        raise ConvergenceError(f"the start at gamma = {gamma:.12g} is not a floppy state: "
                               f"max |l - l0| = {worst:.3g} > start_tol = {s.start_tol:g}")
    projected, ok, made = project(c, solver, x, gamma, s.tol, s.corrections)
    if ok:  # else the start is too close to the fold for Gauss-Newton: Newton takes it
        x = projected
    h, steps, factorizations = s.step if ok else 0.0, 0, made
    while True:
        r, length = c.geometry(x, gamma)
        a = solver.at(r, length)
        y = solver.multipliers(a)
        factorizations += 1
        tangent = -(solver.R.T @ y)
        if h < s.min_step or steps >= s.max_steps:
            break
        trial = affine(x + direction * h * tangent, direction * h, c.dim)
        moved, ok, made = project(c, solver, trial, gamma + direction * h, s.path_tol,
                                  s.corrections)
        factorizations += made
        if ok and _jumped(c, r, moved, gamma + direction * h, direction * h):
            ok = False
        if ok:
            x, gamma, steps = moved, gamma + direction * h, steps + 1
            h = 2.0 * h if made <= 3 else h
        else:
            h = 0.25 * h
    stress = direction * y / float(a @ y)
    return Branch(x, gamma, stress, float(np.linalg.norm(tangent)), steps, factorizations)


def _jumped(c: BondConstraints, r: np.ndarray, x: np.ndarray, gamma: float, dgamma: float
            ) -> bool:
    """Did a bond change its periodic image in a step (from bond vectors r, by a strain
    dgamma, to flat x at gamma)? Its vector then moves by more than a quarter of its rest
    length: not a motion along the floppy manifold but a jump across the box."""
    moved = affine(r.ravel(), dgamma, c.dim).reshape(r.shape)
    return bool(np.any(np.linalg.norm(c.geometry(x, gamma)[0] - moved, axis=1)
                       > 0.25 * c.rest))


class FoldSystem:
    """The symmetric fold system of one network in the unknowns (u, gamma, s), u the
    displacement from the affine image (module docstring), with its fixed sparsity pattern:

        [ H + rho R^T K R + prox    h + rho R^T K a     R^T    ]
        [ (sym)                     g + rho a^T K a     a^T    ]
        [ R                         a                   -delta ]

    H = sum_b s_b d2l_b/du2, h = sum_b s_b d2l_b/du dgamma, g = sum_b s_b d2l_b/dgamma2,
    K = diag(mu / l0): the Newton matrix of the fold equations with rho K (A du + F) added to
    the first rows (A = [R a]), which leaves the step unchanged."""

    def __init__(self, c: BondConstraints):
        self.c = c
        d, nb, n = c.dim, len(c.bonds), c.size
        i, j = c.bonds[:, 0], c.bonds[:, 1]
        p, q = np.meshgrid(np.arange(d), np.arange(d), indexing="ij")
        p, q = p.ravel(), q.ravel()
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        rows = [lo[:, None] * d + p, hi[:, None] * d + p, lo[:, None] * d + p]
        cols = [lo[:, None] * d + q, hi[:, None] * d + q, hi[:, None] * d + q]
        self._upper = (rows[0] <= cols[0])[0]                  # upper entries of a d x d block
        r = np.concatenate([rows[0][:, self._upper], rows[1][:, self._upper], rows[2]], axis=1)
        k = np.concatenate([cols[0][:, self._upper], cols[1][:, self._upper], cols[2]], axis=1)
        self.n = n + 1 + nb
        ends = np.concatenate([i[:, None] * d + np.arange(d), j[:, None] * d + np.arange(d)], 1)
        self._rows = np.concatenate([r.ravel(), np.arange(n + 1), np.arange(n),
                                     ends.ravel(), np.full(nb, n), n + 1 + np.arange(nb)])
        self._cols = np.concatenate([k.ravel(), np.arange(n + 1), np.full(n, n),
                                     np.repeat(n + 1 + np.arange(nb), 2 * d),
                                     n + 1 + np.arange(nb), n + 1 + np.arange(nb)])
        self.factor = Factor(UpperPattern(self._rows, self._cols, self.n))

    def values(self, r: np.ndarray, length: np.ndarray, s: np.ndarray, rho: float,
               prox: float, delta: float) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix]:
        """(values on the pattern, a = dl/dgamma, R) at bond vectors r, lengths l and
        self-stress s."""
        c = self.c
        n_hat = r / length[:, None]
        uu, ug, gg = c.second_derivatives(r, length)
        R, a = c.rigidity(r, length)
        stiff = 1.0 / c.rest  # K in units of mu
        block = s[:, None, None] * uu + rho * stiff[:, None, None] * (
            n_hat[:, :, None] * n_hat[:, None, :])
        flat = block.reshape(len(s), -1)
        w = s[:, None] * ug + (rho * stiff * a)[:, None] * n_hat
        column = _scatter(c, w)
        corner = float(s @ gg + rho * np.sum(stiff * a * a))
        return np.concatenate([
            np.concatenate([flat[:, self._upper], flat[:, self._upper], -flat], 1).ravel(),
            np.full(c.size, prox), [corner + prox], column,
            np.concatenate([-n_hat, n_hat], axis=1).ravel(), a, np.full(len(s), -delta)]), a, R


def _scatter(c: BondConstraints, w: np.ndarray) -> np.ndarray:
    """B^T w: +w_b on node j, -w_b on node i (flat, N dim)."""
    d, nodes = c.dim, c.network.n_nodes
    idx = np.concatenate([c.bonds[:, 1], c.bonds[:, 0]])
    vals = np.concatenate([w, -w])
    return np.stack([np.bincount(idx, weights=vals[:, k], minlength=nodes) for k in range(d)],
                    axis=1).ravel()


def newton_fold(c: BondConstraints, x: np.ndarray, gamma: float, stress: np.ndarray,
                direction: int, settings: FoldSettings = FoldSettings()
                ) -> tuple[np.ndarray, float, np.ndarray, int]:
    """Newton on the fold system (:class:`FoldSystem`) from (x, gamma, s) near the fold, to
    max |l - l0|, max |R^T s| / max |s| and |a . s - direction| all <= ``settings.newton_tol``:
    (flat x, gamma, s, iterations); ConvergenceError after ``settings.newton`` iterations.

    rho = 10 max |s| l0_max weighs the augmented term; the shift ``prox`` rho on the
    displacement rows damps the floppy modes that s does not reach (the parts of the network
    that carry no stress stay where they are), ``prox`` on the stress rows the
    self-stresses the network had already. The damping makes the last iterations converge
    linearly (the soft floppy modes that s stabilizes); a smaller one diverged."""
    system = FoldSystem(c)
    x, s = np.asarray(x, dtype=float).ravel(), np.asarray(stress, dtype=float)
    n, k = c.size, 1.0 / c.rest
    rho = 10.0 * float(np.abs(s).max()) * float(c.rest.max())
    for it in range(settings.newton + 1):
        r, length = c.geometry(x, gamma)
        f = length - c.rest
        values, a, R = system.values(r, length, s, rho, settings.prox * rho, settings.prox)
        gx, gg = R.T @ s, float(a @ s) - direction
        residual, imbalance = float(np.abs(f).max()), float(np.abs(gx).max() / np.abs(s).max())
        tol = settings.newton_tol
        if residual <= tol and imbalance <= tol and abs(gg) <= tol:
            return x, gamma, s, it
        if it == settings.newton or not np.isfinite(residual):
            break
        solve = system.factor.factor(values)
        step = solve(-np.concatenate([gx + rho * (R.T @ (k * f)), [gg + rho * a @ (k * f)], f]))
        x = affine(x + step[:n], step[n], c.dim)
        gamma, s = gamma + step[n], s + step[n + 1:]
    raise ConvergenceError(f"Newton on the fold system did not converge in {settings.newton} "
                           f"iterations (max |l - l0| {residual:.3g}, imbalance "
                           f"{imbalance:.3g}, a . s - direction {gg:.3g}, gamma {gamma:.12g})")
