"""The fold of a floppy branch and what it says about gamma_c+: tensions, K_c, stability.

At the fold (x*, gamma*) of :mod:`.fold` every bond is at rest and the rigidity matrix R has
a state of self-stress carrying shear stress. Just above, at gamma* + s dgamma (s the
direction), the relaxed state is rigid; to first order in dgamma its bond stretch is
s dgamma e*, where e* = a + R u* is the residual of the least-squares problem
min_u |a + R u|_K (K = diag(mu / l0), a = dl/dgamma): the part of the affine stretch that no
floppy motion can undo. Hence

* the tensions t = dgamma s K e* (``tensions``: per unit excess strain), a self-stress
  (R^T K e* = 0) orthogonal in K^-1 to the self-stresses the network already had;
* the energy dgamma^2 e*^T K e* / 2 and K_c = e*^T K e* / V (paper Eq. 2 at gamma_c+; V the
  area in 2D), with no sweep state at all;
* prestress stability: the Hessian R^T K R + dgamma G(t) (G(t) = sum_b t_b d2l_b/du2) is
  positive definite on the floppy modes that carry stress: the fold is a maximum of the
  strain on the floppy manifold, and the state just above it a minimum, not a saddle.

:func:`find_fold` runs the continuation and Newton of :mod:`.fold` and returns a
:class:`Fold` with these; it passes folds that are not prestress stable (saddles of the
strain on the floppy manifold, beyond which the branch goes on).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConvergenceError
from ..physics.conventions import MU
from ..physics.energy import HessianPattern
from ..physics.network import Network
from .constraints import BondConstraints, affine
from .factorization import ShiftedHessian
from .fold import FoldSettings, continue_branch, newton_fold
from .polish import polish_bonds

#: Shift of the Hessian solves and checks, in units of the stiffest bond mu / l0_min.
SHIFT = 1e-12


@dataclass(frozen=True)
class Fold:
    """The fold of the floppy branch of one network in one direction.

    x            node positions (N, dim) at the fold (length)
    gamma        the fold strain gamma* (signed)
    tensions     bond tensions per unit excess strain just above the fold (Nb,) (force)
    modulus      K_c = e*^T K e* / V (energy / length^dim)
    stable       the state just above is a minimum (prestress stability, module docstring)
    residual     max |l - l0| at the fold (length); ``imbalance`` max |R^T t| / max |t|
    handover     strain where the (last) continuation handed over to Newton
    steps, newton  continuation steps and Newton iterations (every pass)
    factorizations  sparse factorizations made (continuation, Newton, response)
    """

    x: np.ndarray
    gamma: float
    tensions: np.ndarray
    modulus: float
    stable: bool
    residual: float
    imbalance: float
    handover: float
    steps: int
    newton: int
    factorizations: int

    def threshold_strain(self, threshold: float, direction: int) -> float:
        """Where the rigid branch from the fold reaches |sigma_s| = ``threshold`` to first
        order, gamma* + s threshold / K_c: the bisection's gamma_c up to its bracket."""
        return self.gamma + direction * threshold / self.modulus


def _hessian(c: BondConstraints, pattern: HessianPattern, x: np.ndarray, gamma: float,
             mu: float, tensions: np.ndarray | None):
    """The bond Hessian mu/l0 n n^T + t/l (1 - n n^T) with tensions ``tensions`` (None:
    the bonds' own, here zero) at flat x, gamma; also (R, a) there."""
    r, length = c.geometry(x, gamma)
    n = r / length[:, None]
    nn = n[:, :, None] * n[:, None, :]
    blocks = (mu / c.rest)[:, None, None] * nn
    if tensions is not None:
        blocks = blocks + (tensions / length)[:, None, None] * (np.eye(c.dim) - nn)
    return pattern(blocks), c.rigidity(r, length)


def critical_response(c: BondConstraints, x: np.ndarray, gamma: float, direction: int,
                      mu: float = MU, excess: float = 1e-6, refine: int = 2
                      ) -> tuple[np.ndarray, float, bool, float]:
    """(tensions per unit excess strain, K_c, stable, imbalance) at the fold (x, gamma)
    (module docstring); stability is checked on the Hessian at excess strain ``excess``."""
    pattern = HessianPattern(c.network.n_nodes, c.dim, c.bonds)
    floor = SHIFT * mu / float(c.rest.min())
    h, (R, a) = _hessian(c, pattern, x, gamma, mu, None)
    k = mu / c.rest
    solve = ShiftedHessian(h, floor).factor(floor)
    rhs = -(R.T @ (k * a))
    u = solve(rhs)
    for _ in range(refine):
        u = u + solve(rhs - h @ u)
    e = a + R @ u
    tensions = direction * k * e
    modulus = float(e @ (k * e)) / c.network.box.volume
    imbalance = float(np.abs(R.T @ tensions).max() / np.abs(tensions).max())
    stiff, _ = _hessian(c, pattern, x, gamma, mu, excess * tensions)
    stable = ShiftedHessian(stiff, floor).factor(floor) is not None
    return tensions, modulus, stable, imbalance


def find_fold(network: Network, positions: np.ndarray, gamma: float, direction: int, *,
              mu: float = MU, settings: FoldSettings = FoldSettings(),
              excess: float = 1e-6) -> Fold:
    """The end of the floppy branch through the floppy state (``positions`` (N, dim),
    ``gamma``) in the shear ``direction``: :func:`fold_point`, then the response just above
    (:func:`critical_response`, stability at ``excess``). A fold that is not prestress
    stable is a saddle of the strain on the floppy manifold, not the branch's end: the state
    sheared by s ``excess`` from it is relaxed (:func:`polish_bonds`), and if that is floppy
    the branch is followed on from there, at most ``settings.escapes`` times. ``steps``,
    ``newton`` and ``factorizations`` of the result count every pass."""
    c = BondConstraints(network)
    x, steps, newton, factorizations = np.asarray(positions, dtype=float), 0, 0, 0
    for escape in range(settings.escapes + 1):
        x_f, gamma_f, handover, counts = fold_point(c, x, gamma, direction, settings)
        steps, newton, factorizations = (a + b for a, b in zip((steps, newton, factorizations),
                                                                counts))
        tensions, modulus, stable, imbalance = critical_response(c, x_f, gamma_f, direction,
                                                                 mu, excess)
        factorizations += 3
        if stable or escape == settings.escapes:
            break
        gamma = gamma_f + direction * excess
        up = affine(x_f, direction * excess, c.dim).reshape(-1, c.dim)
        x, *_ = polish_bonds(network, up, c.box(gamma), mu=mu, ftol=1e-13, maxiter=2000)
        if np.abs(c.residual(x.ravel(), gamma)).max() > settings.start_tol:
            break  # rigid above the saddle after all: its fold stands
    residual = float(np.abs(c.residual(x_f, gamma_f)).max())
    return Fold(x_f.reshape(-1, c.dim), float(gamma_f), tensions, modulus, stable, residual,
                imbalance, float(handover), steps, newton, factorizations)


def fold_point(c: BondConstraints, positions: np.ndarray, gamma: float, direction: int,
               settings: FoldSettings) -> tuple[np.ndarray, float, float, tuple[int, int, int]]:
    """Continuation and Newton on the fold system: (flat x*, gamma*, the handover strain,
    (steps, Newton iterations, factorizations)). Where Newton does not converge the
    continuation goes on from where it stopped with a 100x smaller ``min_step``,
    ``settings.retries`` times; ConvergenceError if the start is not floppy or Newton does
    not converge then."""
    branch = continue_branch(c, positions, gamma, direction, settings)
    steps, factorizations = branch.steps, branch.factorizations
    for retry in range(settings.retries + 1):
        try:
            x, gamma_f, _, iterations = newton_fold(c, branch.x, branch.gamma, branch.stress,
                                                    direction, settings)
            return x, gamma_f, branch.gamma, (steps, iterations,
                                             factorizations + iterations + 1)
        except ConvergenceError:  # not yet in Newton's basin: continue closer to the fold
            factorizations += settings.newton
            if retry == settings.retries:
                raise
            settings = replace(settings, min_step=settings.min_step / 100, step=1e-9)
            branch = continue_branch(c, branch.x, branch.gamma, direction, settings)
            steps, factorizations = steps + branch.steps, factorizations + branch.factorizations
