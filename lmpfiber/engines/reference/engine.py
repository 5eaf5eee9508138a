"""Quasi-static simple shear with scipy: the independent reference for the LAMMPS engine.

Relaxation is L-BFGS (scipy ``L-BFGS-B``, unbounded) followed by a damped Newton method with
the exact sparse Hessian (:mod:`.minimize`) until the largest force component is below
``gtol``. Strain is applied as LAMMPS ``change_box ... remap`` does: positions move affinely
with the box, x += dgamma (y - y_origin) in 2D (z in 3D), and the shear tilt is kept in
[-Lx/2, Lx/2] by subtracting whole box periods (the periodic lattice is unchanged). Imports
the physics only: neither the production solvers nor LAMMPS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from ...errors import check_integer, check_range, check_type
from ...io.data_codec import data_class
from ...physics.bending import bending_triplets
from ...physics.conventions import MU, SHEAR_TILT
from ...physics.energy import ROUND_OFF_ALLOWANCE, bond_objective, stress
from ...physics.network import Box, Network
from ...physics.shear import strained_box
from ..base import StepResult, check_loosen
from .bending import (bending_energy, bending_gradient, bending_hessian, bending_stress,
                      deflections)
from .minimize import damped_newton, lbfgs

#: Smallest damping of the Newton stage, in units of the stiffest bond mu / l0_min.
_DAMPING_FLOOR = 1e-12


@data_class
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
                    the deflection (:mod:`.bending`); 0: central forces
    gtol            force tolerance: relaxed when max |force component| < gtol (force units)
    maxiter         iteration cap of the L-BFGS stage
    newton_maxiter  iteration cap of the damped Newton stage
    """

    def __init__(self, network: Network, *, mu: float = MU, kappa: float = 0.0,
                 gtol: float = 1e-12, maxiter: int = 100_000, newton_maxiter: int = 500):
        self.network = check_type("network", network, Network)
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
        """Minimize the energy at the current strain: L-BFGS, then the damped Newton of
        :mod:`.minimize`, to max |force component| < loosen x gtol."""
        net, box, mu, shape = self.network, self.box, self.mu, self._x.shape
        gtol = self.gtol * check_loosen(loosen)
        args = (box, net.bonds, net.rest_lengths, mu)
        bend = (box, self._triplets, self._k_bend) if self.kappa > 0 else None
        fun, hess, change = objective(net, box, mu, bend)

        l0_min = float(net.rest_lengths.min(initial=np.inf))
        # single-threaded BLAS: the many tiny L-BFGS updates are far slower with thread pools
        with threadpool_limits(limits=1, user_api="blas"):
            x, nit, nfev = lbfgs(self._x.ravel(), fun, gtol=gtol, maxiter=self.maxiter)
            x, iterations, evaluations, stop = damped_newton(
                x, fun, hess, change, dim=net.dim, gtol=gtol, maxiter=self.newton_maxiter,
                floor=_DAMPING_FLOOR * mu / l0_min, max_move=0.1 * l0_min)
        self._x = x.reshape(shape)
        e, g = fun(x)
        fmax = float(np.abs(g).max(initial=0.0))
        sigma = np.array(stress(self._x, *args))
        if bend:
            sigma += bending_stress(self._x, *bend)
        return StepResult(gamma=self._gamma, energy=e, stress=tuple(float(v) for v in sigma),
                          iterations=nit + iterations,
                          evaluations=nfev + evaluations,
                          fnorm=float(np.linalg.norm(g)), fmax=fmax, stop=stop,
                          converged=fmax < gtol)


def objective(network: Network, box: Box, mu: float, bend: tuple | None = None
              ) -> tuple[Callable, Callable, Callable]:
    """``(fun, hess, change)`` of :func:`lmpfiber.physics.energy.bond_objective`, with the
    exact bending terms of :mod:`.bending` added when ``bend = (box, triplets, k)``. Their
    change is a difference of totals, whose round-off is eps (|E_b| + (coordinate size /
    l0_min) sum k |phi|) (a deflection's error is eps x coordinate size / bond length), times
    the allowance of :func:`lmpfiber.physics.energy.energy_change`."""
    bond_fun, bond_hess, bond_change = bond_objective(network, box, mu)
    if not bend:
        return bond_fun, bond_hess, bond_change
    shape = (network.n_nodes, network.dim)

    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        e, g = bond_fun(x)
        return (e + bending_energy(x.reshape(shape), *bend),
                g + bending_gradient(x.reshape(shape), *bend).ravel())

    def hess(x: np.ndarray) -> sp.spmatrix:
        # summed as COO: a sparse sum would drop exact zeros and change the pattern with x
        h, b = bond_hess(x).tocoo(), bending_hessian(x.reshape(shape), *bend).tocoo()
        return sp.coo_matrix((np.r_[h.data, b.data], (np.r_[h.row, b.row], np.r_[h.col, b.col])),
                             shape=h.shape).tocsr()

    def change(x: np.ndarray, step: np.ndarray) -> tuple[float, float]:
        de, tol = bond_change(x, step)
        before = bending_energy(x.reshape(shape), *bend)
        de += bending_energy((x + step).reshape(shape), *bend) - before
        phi = deflections(x.reshape(shape), *bend[:2])
        size = float(np.abs(x).max()) / float(network.rest_lengths.min())
        tol += ROUND_OFF_ALLOWANCE * np.finfo(float).eps * (
            abs(before) + size * float(np.sum(bend[2] * np.abs(phi))))
        return de, tol

    return fun, hess, change
