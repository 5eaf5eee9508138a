"""Quasi-static simple shear with scipy: the independent reference for the LAMMPS engine.

Relaxation is L-BFGS (scipy ``L-BFGS-B``, unbounded) followed by a trust-region Newton polish
with the exact sparse Hessian (:func:`newton_polish`) until the largest force component is
below ``gtol``. Strain is applied as LAMMPS ``change_box ... remap`` does: positions move affinely
with the box, x += dgamma (y - y_origin) in 2D (z in 3D), and the shear tilt is kept in
[-Lx/2, Lx/2] by subtracting whole box periods (the periodic lattice is unchanged).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Callable

import numpy as np
import qdldl
import scipy.optimize as so
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from ..conventions import MU, SHEAR_TILT
from ..errors import ConvergenceError, check_integer, check_range
from ..network import Box, Network
from ..observables import strained_box
from ..shear import StepResult, check_loosen
from ..bending import bending_triplets
from .bending import (bending_energy, bending_gradient, bending_hessian, bending_stress,
                      deflections)
from .chains import reduce_chains
from .energy import (ROUND_OFF_ALLOWANCE, HessianPattern, bond_geometry, energy_and_gradient,
                     energy_change, hessian_blocks, last_two, stress)

#: Trust radius bounds of the Newton polish, in units of its initial radius.
_RADIUS_MIN, _RADIUS_MAX = 1e-14, 10.0
#: Shift (More-Sorensen) iterations per trust-region step.
_SHIFT_ITERATIONS = 10
#: :func:`polish_bonds` reduces chains to ropes above this rms bond strain, and leaves explicit
#: the chains whose end-to-end distance is within ``_ROPE_STRAIGHT`` of their contour.
_ROPE_STRAIN, _ROPE_STRAIGHT = 1e-3, 1e-2
#: Shift floor, in units of the stiffest bond mu / l0_min; regularizes the floppy modes.
_SHIFT_FLOOR = 1e-12
#: Step halvings of the negative-curvature search.
_NC_HALVINGS = 20
#: Shortest accepted trust-region step, in units of the radius, above the smallest positive
#: definite shift (0.5 made the W = 70 valley descent of near_critical.md 28 % slower per
#: iteration; 0.7 and 0.9 progress as the exact fit does).
_STEP_SHORT = 0.7
#: Largest first-order correction of a trust-region step in the shift, relative to the step.
_EXTRAPOLATE = 1.0
#: Iterations over which :func:`newton_polish` measures its pace for the ``stall`` test.
_STALL_WINDOW = 50


@dataclass(frozen=True)
class ReferenceState:
    """Snapshot of a :class:`ReferenceShear`: node positions and true (unwrapped) strain."""

    positions: np.ndarray
    gamma: float


class ReferenceShear:
    """A network held at simple shear strain ``gamma`` and relaxed with scipy.

    network         the undeformed network (its box tilt defines gamma = 0)
    mu              bond stretching modulus (energy / length)
    kappa           bending rigidity along fibers (energy x length), exact harmonic energy in
                    the deflection (:mod:`lmpfiber.reference.bending`); 0: central forces
    gtol            force tolerance: relaxed when max |force component| < gtol (force units)
    maxiter         iteration cap of the L-BFGS stage
    newton_maxiter  iteration cap of the Newton polish
    """

    def __init__(self, network: Network, *, mu: float = MU, kappa: float = 0.0,
                 gtol: float = 1e-12, maxiter: int = 100_000, newton_maxiter: int = 500):
        self.network = network
        self.mu = check_range("mu", float(mu), 0.0, lo_open=True)
        self.kappa = check_range("kappa", float(kappa), 0.0)
        if self.kappa > 0:
            self._triplets, l_ijk = bending_triplets(network)
            self._k_bend = self.kappa / l_ijk
        self.gtol = check_range("gtol", float(gtol), 0.0, lo_open=True)
        self.maxiter = check_integer("maxiter", maxiter, 1)
        self.newton_maxiter = check_integer("newton_maxiter", newton_maxiter, 1)
        self._gamma = 0.0
        self._x = np.array(network.positions, dtype=float)

    # -- state --------------------------------------------------------------------------------
    @property
    def gamma(self) -> float:
        """True (unwrapped) shear strain, gamma = (tilt - tilt0) / L."""
        return self._gamma

    @property
    def box(self) -> Box:
        """Current box: shear tilt tilt0 + gamma L, wrapped into [-Lx/2, Lx/2]."""
        return strained_box(self.network.box, self._gamma)

    def positions(self) -> np.ndarray:
        """Current node positions (N, dim), network node order, not wrapped into the box."""
        return self._x.copy()

    def save_state(self) -> ReferenceState:
        return ReferenceState(self._x.copy(), self._gamma)

    def restore_state(self, state: ReferenceState) -> None:
        self._x = np.array(state.positions, dtype=float)
        self._gamma = float(state.gamma)

    # -- deformation and relaxation -----------------------------------------------------------
    def step_to(self, gamma: float, loosen: float = 1.0) -> StepResult:
        """Affine simple shear from the current strain to ``gamma``, then :meth:`relax`."""
        _, moved, across = SHEAR_TILT[self.network.dim]
        dgamma = float(gamma) - self._gamma
        self._x[:, moved] += dgamma * (self._x[:, across] - self.network.box.origin[across])
        self._gamma = float(gamma)
        return self.relax(loosen)

    def relax(self, loosen: float = 1.0) -> StepResult:
        """Minimize the energy at the current strain: L-BFGS, then :func:`newton_polish`, to
        max |force component| < loosen x gtol."""
        net, box, mu, shape = self.network, self.box, self.mu, self._x.shape
        gtol = self.gtol * check_loosen(loosen)
        args = (box, net.bonds, net.rest_lengths, mu)
        bend = (box, self._triplets, self._k_bend) if self.kappa > 0 else None
        fun, hess, change = objective(net, box, mu, bend)

        l0_min = float(net.rest_lengths.min(initial=np.inf))
        # single-threaded BLAS: the many tiny L-BFGS updates are far slower with thread pools
        with threadpool_limits(limits=1, user_api="blas"):
            res = so.minimize(fun, self._x.ravel(), jac=True, method="L-BFGS-B",
                              options={"maxiter": self.maxiter, "maxfun": 2 * self.maxiter,
                                       "maxcor": 30, "ftol": 0.0, "gtol": gtol})
            x, iterations, evaluations, stop = newton_polish(
                res.x, fun, hess, change, dim=net.dim,
                gtol=gtol, maxiter=self.newton_maxiter,
                shift_floor=_SHIFT_FLOOR * mu / l0_min, radius=0.1 * l0_min)
        self._x = x.reshape(shape)
        e, g = fun(x)
        fmax = float(np.abs(g).max(initial=0.0))
        sigma = np.array(stress(self._x, *args))
        if bend:
            sigma += bending_stress(self._x, *bend)
        return StepResult(gamma=self._gamma, energy=e, stress=tuple(float(v) for v in sigma),
                          iterations=int(res.nit) + iterations,
                          evaluations=int(res.nfev) + evaluations,
                          fnorm=float(np.linalg.norm(g)), fmax=fmax, stop=stop,
                          converged=fmax < gtol)


def objective(network: Network, box: Box, mu: float, bend: tuple | None = None
              ) -> tuple[Callable, Callable, Callable]:
    """``(fun, hess, change)`` of a network at fixed ``box`` on flat positions (N*dim,):
    ``fun(x) -> (E, dE/dx)`` (energy, force units), ``hess(x)`` the exact sparse Hessian
    (energy/length^2) and ``change(x, step) -> (E(x + step) - E(x), its round-off)``, the
    bond part by :func:`.energy.energy_change` (no difference of totals), as
    :func:`newton_polish` takes them. ``bend = (box, triplets, k)`` adds the exact bending
    terms of :mod:`.bending`; their change is a difference of totals, whose round-off is
    eps (|E_b| + (coordinate size / l0_min) sum k |phi|) (a deflection's error is eps x
    coordinate size / bond length), times the allowance of :func:`.energy.energy_change`."""
    shape = (network.n_nodes, network.dim)
    args = (box, network.bonds, network.rest_lengths, mu)
    geometry = last_two(lambda x: bond_geometry(x.reshape(shape), *args[:2]))

    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        e, g = energy_and_gradient(x.reshape(shape), *args, geometry=geometry(x))
        if bend:
            e += bending_energy(x.reshape(shape), *bend)
            g += bending_gradient(x.reshape(shape), *bend)
        return e, g.ravel()

    pattern = HessianPattern(*shape, network.bonds)

    def hess(x: np.ndarray) -> sp.spmatrix:
        h = pattern(hessian_blocks(x.reshape(shape), *args, geometry=geometry(x)))
        if not bend:
            return h
        # summed as COO: a sparse sum would drop exact zeros and change the pattern with x
        h, b = h.tocoo(), bending_hessian(x.reshape(shape), *bend).tocoo()
        return sp.coo_matrix((np.r_[h.data, b.data], (np.r_[h.row, b.row], np.r_[h.col, b.col])),
                             shape=h.shape).tocsr()

    def change(x: np.ndarray, step: np.ndarray) -> tuple[float, float]:
        de, tol = energy_change(x.reshape(shape), *args[:3], step.reshape(shape), mu,
                                geometry=geometry(x))
        if bend:
            before = bending_energy(x.reshape(shape), *bend)
            de += bending_energy((x + step).reshape(shape), *bend) - before
            phi = deflections(x.reshape(shape), *bend[:2])
            size = float(np.abs(x).max()) / float(network.rest_lengths.min())
            tol += ROUND_OFF_ALLOWANCE * np.finfo(float).eps * (
                abs(before) + size * float(np.sum(bend[2] * np.abs(phi))))
        return de, tol

    return fun, hess, change


def polish_bonds(network: Network, positions: np.ndarray, box: Box, *, mu: float = MU,
                 ftol: float, maxiter: int = 100, stall: float | None = None
                 ) -> tuple[np.ndarray, int, int, str]:
    """:func:`newton_polish` of a central-force network at fixed ``box`` from ``positions``
    (N, dim) until the 2-norm of the global force vector is below ``ftol`` (force units, the
    LAMMPS ``minimize`` criterion); returns (positions (N, dim), iterations, evaluations, stop).
    Used by the LAMMPS engine (``Minimizer(polish="newton")``) on positions gathered from it.

    A state strained well past rigidity (rms bond strain sqrt(2 E / (mu sum l0)) above
    ``_ROPE_STRAIN``) is polished with its chains of 2-coordinated nodes reduced to ropes
    (:mod:`.chains`, those near their contour left explicit), then the chains' inner nodes
    are put back at their minima: W = 100, a sweep state (-1, gamma = -0.5595, rms strain
    0.04) that FIRE and the full-network Newton drained for 326 s (533k iterations) through
    chains about to buckle took 5 iterations (0.2 s) from force 1e-9 (in the ladder: 7106
    FIRE and Newton iterations, 1.7 s). A chain the expansion cannot lay out (a slack chain
    of unequal bonds, :meth:`.chains.ChainReduction.expand`) hands the rest of the iteration
    budget to the full network, from the expanded state. Near gamma_c the found
    state depends on the path, and there the reduction changes it: with ropes at every state
    the W = 50 -1 bisection ended on another floppy state at one trial (rigid for plain FIRE
    and the full-network ladder) and gamma_c moved by 6.4e-6 relative; so states nearer
    rigidity, all floppy ones among them, are polished on the full network
    (``benchmarks/results/near_critical.md``, session 13). ``stall``: as in
    :func:`newton_polish`."""
    check_range("ftol", float(ftol), 0.0, lo_open=True)
    maxiter = check_integer("maxiter", maxiter, 1)
    if stall is not None:
        check_range("stall", float(stall), 0.0, lo_open=True)
    x0 = np.asarray(positions, dtype=float)
    l0 = network.rest_lengths
    options = dict(dim=network.dim, gtol=float(ftol), maxiter=maxiter,
                   shift_floor=_SHIFT_FLOOR * mu / float(l0.min(initial=np.inf)),
                   radius=0.1 * float(l0.min(initial=np.inf)), order_norm=2, stall=stall)
    full = objective(network, box, mu)
    strained = full[0](x0.ravel())[0] > 0.5 * mu * _ROPE_STRAIN ** 2 * float(l0.sum())
    iterations, evaluations, stop = 0, 1, ""
    with threadpool_limits(limits=1, user_api="blas"):
        if strained:
            reduced = reduce_chains(network, x0, box, straight=_ROPE_STRAIGHT)
            x, iterations, evals, stop = newton_polish(reduced.x, *reduced.objective(mu),
                                                       **options)
            x0, unlaid = reduced.expand(x)
            evaluations += evals
            if unlaid == 0 or iterations >= maxiter:
                return x0, iterations, evaluations, stop
            # a slack chain of unequal bonds whose arc was not found: on all nodes from there
            stop = f"ropes ({iterations} it, {unlaid} chains not laid out): {stop}; then "
            options["maxiter"] = maxiter - iterations
        x, more, evals, last = newton_polish(x0.ravel(), *full, **options)
    return (x.reshape(network.n_nodes, network.dim), iterations + more, evaluations + evals,
            stop + last)


def newton_polish(x: np.ndarray, fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
                  hess: Callable[[np.ndarray], sp.spmatrix],
                  change: Callable[[np.ndarray, np.ndarray], tuple[float, float]], *,
                  dim: int, gtol: float,
                  maxiter: int, shift_floor: float, radius: float, order_norm: float = np.inf,
                  stall: float | None = None) -> tuple[np.ndarray, int, int, str]:
    """Trust-region Newton minimization to ||g|| < gtol; returns (x, iterations, evaluations,
    stop). ``order_norm`` is the norm of the test: inf (default) the largest component, 2 the
    2-norm of the global force vector.

    x is flat (N*dim,); ``fun(x) -> (E, g)``, ``hess(x)`` the sparse Hessian and
    ``change(x, step) -> (dE, round-off)`` the energy change of a step. The step solves
    (H + s I) p = -g by a sparse L D L^T factorization (to first order in s after a correction
    of the shift, :func:`_trust_region_step`), with the shift s >= shift_floor chosen so that
    H + s I is positive definite and |p| is about
    the trust radius (More-Sorensen, Nocedal & Wright Alg. 4.3); the floor regularizes the
    floppy (zero) modes, and uniform translations are projected out of p. The search for s
    starts from the previous step's shift (the Hessian changes little between iterations),
    and a first-order correction of the step in s saves most refactorizations (W = 70 near
    gamma_c: 1.25 factorizations per iteration instead of 3.6). The radius starts
    at ``radius`` and follows the ratio of actual to predicted energy change. Within energy
    round-off a step is accepted when it lowers |g|; if it does not and H has an eigenvalue
    below -shift_floor (a saddle), the lowest eigenvector is followed downhill instead.

    ``stall`` (> 0, None: off) ends the minimization early ("stalled") once the iterations
    left (at least ``_STALL_WINDOW``) would, at the pace of the last ``_STALL_WINDOW``, lower
    E by less than ``stall`` x |E| while the force norm has not reached a new low in them: so
    only after 2 ``_STALL_WINDOW`` iterations, and near a rigid minimum, where the energy
    condition holds, a converging run is kept by its new force lows. W = 100: an attempt on a
    rigid trial 1.6e-4 above gamma_c spent 2000 iterations, 38 s, lowering E by 2e-6 of it
    (``benchmarks/results/near_critical.md``, session 14).
    """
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
        if stall is not None and _stalled(dropped, abs(e0 - dropped[-1]), maxiter - iterations,
                                          iterations - lowest_at, stall):
            return x, iterations, evaluations, "stalled"
        iterations += 1
        if h is None:
            h = _ShiftedHessian(hess(x), shift_floor)
        step, shift = _trust_region_step(h, g, delta, dim, shift)
        size = float(np.linalg.norm(step))
        predicted = _model(h.matrix, g, step)
        g_new = fun(x + step)[1]
        de, tol = change(x, step)
        evaluations += 1
        in_noise = abs(de) <= tol or predicted >= 0.0
        if in_noise:
            accept = np.linalg.norm(g_new) < np.linalg.norm(g)
            rho = 1.0 if accept else 0.0
        else:
            rho = de / predicted
            accept = rho > 0.1
        if rho < 0.25:
            delta = 0.25 * min(size, delta)
        elif rho > 0.75 and size > 0.9 * delta:  # (>= 0.7 delta: 46 % more factorizations)
            delta = min(2.0 * delta, _RADIUS_MAX * radius)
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


def _stalled(dropped: list[float], energy: float, left: int, since_lowest: int,
             gain: float) -> bool:
    """The ``stall`` test of :func:`newton_polish`: ``dropped`` the energy lowered after each
    iteration so far, ``energy`` |E| now, ``left`` the iterations left, ``since_lowest`` the
    iterations since the force norm's lowest value."""
    w = _STALL_WINDOW
    if len(dropped) <= w or left < w or since_lowest < w:
        return False
    return (dropped[-1] - dropped[-1 - w]) / w * left < gain * energy


class _Factorizations:
    """L D L^T factorizations (qdldl, no pivoting, AMD fill-reducing order) of symmetric
    matrices with one sparsity pattern, given in canonical CSR (sorted, no duplicates); qdldl
    factors their upper triangle in CSC, every diagonal entry stored. The ordering, the
    symbolic analysis and the map from the CSR entries to that upper triangle are made once
    per pattern (and solver slot); each later factorization is numeric only (W = 70 Hessian:
    2.7 ms, against 10 ms for the SuperLU LU of the full matrix it replaces,
    ``benchmarks/results/near_critical.md``).

    Two solver slots, so that a positive definite factorization can be kept while other
    shifts are tried; every factorization has a token, and a solver is valid only while its
    slot still holds the factorization of that token (:meth:`valid`). One instance per pattern
    and thread is reused (:meth:`of`): a polish and the next share their analysis."""

    _cache = threading.local()

    def __init__(self, pattern: sp.csr_matrix):
        n = pattern.shape[0]
        self.shape = pattern.shape
        self._csr = (pattern.indptr.copy(), pattern.indices.copy())
        rows = np.repeat(np.arange(n), np.diff(pattern.indptr))
        lower = np.flatnonzero(pattern.indices <= rows)
        stored = np.zeros(n, dtype=bool)
        stored[rows[pattern.indices == rows]] = True
        missing = np.flatnonzero(~stored)  # diagonal entries to store as zeros
        # the lower triangle in CSR is the upper one in CSC (symmetric): column = CSR row
        col, row = np.r_[rows[lower], missing], np.r_[pattern.indices[lower], missing]
        order = np.lexsort((row, col))
        #: position in ``np.append(data, 0)`` of each upper-CSC entry (the 0 for a missing
        #: diagonal entry)
        self._take = np.r_[lower, np.full(len(missing), pattern.nnz)][order]
        self.indices = row[order].astype(np.int32)
        self.indptr = np.searchsorted(col[order], np.arange(n + 1)).astype(np.int32)
        #: positions of the diagonal entries in the upper-CSC data (last in each column)
        self.diagonal = self.indptr[1:] - 1
        self._solvers: list = [None, None]
        self._tokens = [0, 0]
        self._count = 0

    @classmethod
    def of(cls, matrix: sp.csr_matrix) -> "_Factorizations":
        """The factorizations of canonical CSR ``matrix``'s pattern in this thread (a new
        instance when the pattern is not the last one seen)."""
        last = getattr(cls._cache, "last", None)
        if (last is None or last.shape != matrix.shape
                or not all(np.array_equal(a, b)
                           for a, b in zip(last._csr, (matrix.indptr, matrix.indices)))):
            last = cls._cache.last = cls(matrix)
        return last

    def upper(self, data: np.ndarray) -> np.ndarray:
        """The upper-CSC data of the matrix with CSR ``data`` on this pattern (a new array)."""
        return np.append(data, 0.0)[self._take]

    def factor(self, data: np.ndarray, keep: int | None
               ) -> tuple[int, Callable[[np.ndarray], np.ndarray]] | None:
        """(token, solver b -> M^-1 b) of the matrix M with ``data`` on this pattern if M is
        positive definite (all pivots of L D L^T positive: by Sylvester's law of inertia the
        pivot signs are the eigenvalue signs), else None. The slot of token ``keep`` is left
        as it is."""
        slot = 1 if keep is not None and self._tokens[0] == keep else 0
        m = sp.csc_matrix((data, self.indices, self.indptr), shape=self.shape)
        solver = self._solvers[slot]
        self._count += 1
        self._tokens[slot] = self._count
        if solver is None:
            try:
                solver = qdldl.Solver(m, upper=True)
            except RuntimeError:  # a zero pivot: analyse on a safe matrix, then refactor
                safe = m.copy()
                gershgorin = abs(m).sum(axis=0) + abs(m).sum(axis=1).T  # row sums of M
                safe.data[self.diagonal] += float(gershgorin.max()) + 1.0
                solver = qdldl.Solver(safe, upper=True)
                solver.update(m, upper=True)
            self._solvers[slot] = solver
        else:
            solver.update(m, upper=True)
        pivots = solver.factors()[1]
        if not (np.isfinite(pivots).all() and (pivots > 0.0).all()):
            return None
        return self._count, solver.solve

    def valid(self, token: int) -> bool:
        """Does a slot still hold the factorization of ``token``?"""
        return token in self._tokens


class _ShiftedHessian:
    """H + s I for one Hessian H, factored by :class:`_Factorizations` (the analysis of the
    pattern is shared by all Hessians of the network). The smallest positive definite shift
    (>= the floor, the floor times 8^k) is searched once per Hessian and kept."""

    def __init__(self, h: sp.spmatrix, shift_floor: float):
        h = h.tocsr()
        if not h.has_canonical_format:  # sorted, each entry once (qdldl keeps one of duplicates)
            h = h.copy()
            h.sum_duplicates()
        self.matrix = h
        self.shift_floor = shift_floor
        self._ldl = _Factorizations.of(h)
        self._upper = self._ldl.upper(h.data)
        # (shift, solver, token) of the smallest positive definite and the last factorization
        self._pd: tuple[float, Callable[[np.ndarray], np.ndarray], int] | None = None
        self._last: tuple[float, Callable[[np.ndarray], np.ndarray] | None, int] | None = None

    def factor(self, shift: float) -> Callable[[np.ndarray], np.ndarray] | None:
        """Solver b -> (H + shift I)^-1 b if H + shift I is positive definite, else None
        (the last one is kept: asking again for its shift costs nothing)."""
        if (self._last is None or self._last[0] != shift
                or (self._last[1] is not None and not self._ldl.valid(self._last[2]))):
            done = self._factor(shift)
            self._last = (shift, None, 0) if done is None else (shift, done[1], done[0])
        return self._last[1]

    def _factor(self, shift: float) -> tuple[int, Callable[[np.ndarray], np.ndarray]] | None:
        data = self._upper.copy()
        data[self._ldl.diagonal] += shift
        keep = self._pd[2] if self._pd is not None else None
        return self._ldl.factor(data, keep)

    def start(self, hint: float | None) -> tuple[float, Callable[[np.ndarray], np.ndarray]]:
        """(shift, solver) with H + shift I positive definite: ``hint`` (or 2, 4, 8 times it)
        if it is so and above the smallest such shift found so far, else
        :meth:`positive_definite`."""
        if hint is not None and (self._pd is None or hint > self._pd[0]):
            for _ in range(3):  # a hint below the positive definite range: 2x, 4x, 8x
                if (solve := self.factor(hint)) is not None:
                    return hint, solve
                hint *= 2.0
        return self.positive_definite()

    def positive_definite(self) -> tuple[float, Callable[[np.ndarray], np.ndarray]]:
        """Smallest shift_floor * 8^k (k >= 0) making H + shift I positive definite, and
        its solver."""
        if self._pd is not None and not self._ldl.valid(self._pd[2]):  # overwritten: again
            shift, self._pd = self._pd[0], None
            if (solve := self.factor(shift)) is not None:
                self._pd = shift, solve, self._last[2]
        if self._pd is None:
            shift = self.shift_floor
            for _ in range(64):
                if (solve := self.factor(shift)) is not None:
                    self._pd = shift, solve, self._last[2]
                    break
                shift *= 8.0
            else:
                raise ConvergenceError(f"no shift up to {shift:g} makes the Hessian positive "
                                       "definite")
        return self._pd[:2]

    def smallest(self, shift: float) -> bool:
        """Is ``shift`` the smallest positive definite shift (:meth:`positive_definite`), or
        the floor?"""
        return shift <= self.shift_floor or (self._pd is not None and shift <= self._pd[0])


def _trust_region_step(h: _ShiftedHessian, g: np.ndarray, delta: float, dim: int,
                       hint: float | None = None) -> tuple[np.ndarray, float]:
    """(step, shift): step p(s) = -(H + s I)^-1 g with H + s I positive definite and |step|
    within [0.7, 1.1] delta (shorter only at the smallest positive definite shift). The search
    starts at ``hint`` (the previous step's shift, raised if need be:
    :meth:`_ShiftedHessian.start`), else at the smallest positive definite shift; Newton's
    method on 1/|p(s)| = 1/delta corrects s.
    A correction s -> s' is first taken to first order, p(s) - (s' - s) (H + s I)^-1 p(s), from
    the factorization at hand, when that term is not longer than p(s) (``_EXTRAPOLATE``); only
    when the result misses the window or lowers the quadratic model by less than half the
    Cauchy step's decrease is H + s' I factored. The shift returned is the one aimed at: after
    a correction downwards it may lie below the positive definite range, and
    :meth:`_ShiftedHessian.start` then raises it."""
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


def _follow_negative_curvature(x: np.ndarray, g: np.ndarray, h: _ShiftedHessian,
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
