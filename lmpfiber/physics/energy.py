"""Energy, gradient, Hessian and stress of harmonic bond networks (paper Eqs. 1 and 3).

Pure functions of ``(positions, box, bonds, rest_lengths, mu)``, valid in 2D and 3D:

positions     (N, dim) node coordinates (length units)
box           periodic :class:`~lmpfiber.physics.network.Box`; bond vectors are its minimum images, so
              Lees-Edwards shear is the box tilt
bonds         (Nb, 2) node indices; the bond vector is r = r_j - r_i
rest_lengths  (Nb,) rest lengths l0 (length units)
mu            bond stretching modulus (energy / length)

A bond's energy is mu/2 (l - l0)^2 / l0, its tension t = mu (l - l0) / l0 (force units,
tension positive, :func:`lmpfiber.physics.conventions.bond_tension`) and its stiffness mu / l0.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import scipy.sparse as sp

from .conventions import MU, bond_tension
from .network import Box, Network


def bond_geometry(positions: np.ndarray, box: Box, bonds: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-image bond vectors r_j - r_i, shape (Nb, dim), and lengths l, shape (Nb,)."""
    pos = np.asarray(positions, dtype=float)
    r = box.minimum_image(pos[bonds[:, 1]] - pos[bonds[:, 0]])
    return r, np.linalg.norm(r, axis=1)


def last_two(compute: Callable[[np.ndarray], Any]) -> Callable[[np.ndarray], Any]:
    """``compute`` (e.g. the bond geometry of flat positions) remembered for the last two
    arguments seen: a Newton iteration evaluates the gradient at the trial point, then (if
    accepted) the energy change and the Hessian at it."""
    seen: list[tuple[np.ndarray, Any]] = []

    def cached(x: np.ndarray) -> Any:
        for y, found in seen:
            if np.array_equal(x, y):
                return found
        found = compute(x)
        seen[:] = [(x.copy(), found)] + seen[:1]
        return found

    return cached


def _energy(length: np.ndarray, rest_lengths: np.ndarray, mu: float) -> float:
    return float(0.5 * mu * np.sum((length - rest_lengths) ** 2 / rest_lengths))


def _gradient(n_nodes: int, bonds: np.ndarray, r: np.ndarray, length: np.ndarray,
              rest_lengths: np.ndarray, mu: float) -> np.ndarray:
    f = (bond_tension(length, rest_lengths, mu) / length)[:, None] * r  # dE/dr_j of each bond
    # +f on each bond's node j, then -f on its node i, summed in bond order (as np.add.at
    # would, bit for bit, at a quarter of its cost)
    nodes = np.concatenate([bonds[:, 1], bonds[:, 0]])
    f = np.concatenate([f, -f])
    return np.stack([np.bincount(nodes, weights=f[:, a], minlength=n_nodes)
                     for a in range(r.shape[1])], axis=1)


def energy(positions: np.ndarray, box: Box, bonds: np.ndarray, rest_lengths: np.ndarray,
           mu: float = MU) -> float:
    """Total elastic energy E = mu/2 sum (l - l0)^2 / l0 (energy units), paper Eq. 1."""
    return _energy(bond_geometry(positions, box, bonds)[1], rest_lengths, mu)


def gradient(positions: np.ndarray, box: Box, bonds: np.ndarray, rest_lengths: np.ndarray,
             mu: float = MU) -> np.ndarray:
    """dE/dx, shape (N, dim) (force units; the force on the nodes is its negative)."""
    r, length = bond_geometry(positions, box, bonds)
    return _gradient(len(positions), bonds, r, length, rest_lengths, mu)


def energy_and_gradient(positions: np.ndarray, box: Box, bonds: np.ndarray,
                        rest_lengths: np.ndarray, mu: float = MU, *,
                        geometry: tuple[np.ndarray, np.ndarray] | None = None
                        ) -> tuple[float, np.ndarray]:
    """``(energy(...), gradient(...))`` from one pass over the bonds; ``geometry``: the
    :func:`bond_geometry` of these positions, if already at hand."""
    r, length = bond_geometry(positions, box, bonds) if geometry is None else geometry
    return (_energy(length, rest_lengths, mu),
            _gradient(len(positions), bonds, r, length, rest_lengths, mu))


#: Round-off allowance of an energy change, in units of its estimated round-off.
ROUND_OFF_ALLOWANCE = 64.0


def energy_change(positions: np.ndarray, box: Box, bonds: np.ndarray,
                  rest_lengths: np.ndarray, step: np.ndarray, mu: float = MU, *,
                  geometry: tuple[np.ndarray, np.ndarray] | None = None
                  ) -> tuple[float, float]:
    """Energy change E(x + step) - E(x) without the cancellation of subtracting two totals,
    and its round-off (energy units). ``step`` (N, dim) is a node displacement smaller than
    half a box period.

    Each bond's length change comes from its vector change dr = step_j - step_i as
    dl = dr . (2 r + dr) / (l + l'), its energy change as mu/(2 l0) dl (2 (l - l0) + dl). The
    difference of totals loses eps x (coordinate size) x sum |t| (W = 50, stressed sweep
    state: ~1e-17, the decrease of a Newton step at force 2-norm 1e-8), which this avoids.
    Its round-off, eps x sum (|t| |dr| + |dE_b|) (the first term from the dot product of a
    rotating bond), times :data:`ROUND_OFF_ALLOWANCE`. ``geometry``: the :func:`bond_geometry`
    of ``positions``, if already at hand."""
    r, length = bond_geometry(positions, box, bonds) if geometry is None else geometry
    s = np.asarray(step, dtype=float)
    dr = s[bonds[:, 1]] - s[bonds[:, 0]]
    new = np.linalg.norm(r + dr, axis=1)
    dl = np.einsum("ba,ba->b", dr, 2.0 * r + dr) / (length + new)
    stretch = length - rest_lengths
    de = 0.5 * mu / np.asarray(rest_lengths, dtype=float) * dl * (2.0 * stretch + dl)
    tension = np.abs(bond_tension(length, rest_lengths, mu))
    scale = np.sum(tension * np.linalg.norm(dr, axis=1) + np.abs(de))
    return float(de.sum()), ROUND_OFF_ALLOWANCE * float(np.finfo(float).eps) * float(scale)


def hessian_blocks(positions: np.ndarray, box: Box, bonds: np.ndarray,
                   rest_lengths: np.ndarray, mu: float = MU, *,
                   geometry: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Each bond's Hessian block k = (mu/l0) n n^T + (t/l) (I - n n^T), n = r/l, shape
    (Nb, dim, dim) (energy / length^2); ``geometry``: the :func:`bond_geometry` of
    ``positions``, if already at hand."""
    r, length = bond_geometry(positions, box, bonds) if geometry is None else geometry
    dim = r.shape[1]
    n = r / length[:, None]
    nn = n[:, :, None] * n[:, None, :]
    stiffness = mu / np.asarray(rest_lengths, dtype=float)
    t_over_l = bond_tension(length, rest_lengths, mu) / length
    return stiffness[:, None, None] * nn + t_over_l[:, None, None] * (np.eye(dim) - nn)


class HessianPattern:
    """The sparsity pattern of a bond network's Hessian, built once per network: calling it on
    the bond blocks k of :func:`hessian_blocks` gives the Hessian, +k on the (i,i) and (j,j)
    blocks and -k on (i,j) and (j,i), as a CSR matrix (N*dim, N*dim) in ``x.ravel()`` order with
    sorted indices and every diagonal entry stored (explicit zeros kept), so that all Hessians
    of the network share one pattern."""

    def __init__(self, n_nodes: int, dim: int, bonds: np.ndarray):
        size = n_nodes * dim
        comp = np.arange(dim)
        dof_i = np.asarray(bonds)[:, 0, None] * dim + comp                # (Nb, dim)
        dof_j = np.asarray(bonds)[:, 1, None] * dim + comp
        shape = (len(dof_i), dim, dim)
        rows = np.concatenate([np.broadcast_to(a[:, :, None], shape).ravel()
                               for a in (dof_i, dof_j, dof_i, dof_j)] + [np.arange(size)])
        cols = np.concatenate([np.broadcast_to(b[:, None, :], shape).ravel()
                               for b in (dof_i, dof_j, dof_j, dof_i)] + [np.arange(size)])
        keys, index = np.unique(rows.astype(np.int64) * size + cols, return_inverse=True)
        self._index = index.ravel()
        self._indices = (keys % size).astype(np.int32)
        self._indptr = np.searchsorted(keys // size, np.arange(size + 1)).astype(np.int32)
        for a in (self._indices, self._indptr):  # shared by every Hessian made: read-only
            a.setflags(write=False)
        self.shape = (size, size)

    def __call__(self, k: np.ndarray) -> sp.csr_matrix:
        flat = np.ravel(k)
        values = np.concatenate([flat, flat, -flat, -flat, np.zeros(self.shape[0])])
        data = np.bincount(self._index, weights=values, minlength=len(self._indices))
        return sp.csr_matrix((data, self._indices, self._indptr), shape=self.shape)


def hessian(positions: np.ndarray, box: Box, bonds: np.ndarray, rest_lengths: np.ndarray,
            mu: float = MU) -> sp.csr_matrix:
    """Exact Hessian d2E/dx dx, sparse (N*dim, N*dim), rows/columns in ``x.ravel()`` order:
    the :func:`hessian_blocks` placed by :class:`HessianPattern` (energy / length^2)."""
    n_nodes, dim = np.shape(positions)
    return HessianPattern(n_nodes, dim, bonds)(
        hessian_blocks(positions, box, bonds, rest_lengths, mu))


def stress(positions: np.ndarray, box: Box, bonds: np.ndarray, rest_lengths: np.ndarray,
           mu: float = MU) -> tuple[float, float, float, float, float, float]:
    """Cauchy stress sigma_ab = (1/V) sum_bonds t r_a r_b / l, paper Eq. 3.

    Voigt order (xx, yy, zz, xy, xz, yz), energy / length^dim; V is the area in 2D. Tension
    gives sigma > 0 (sigma = -p_virial of LAMMPS); components absent in 2D are 0.
    """
    r, length = bond_geometry(positions, box, bonds)
    dim = r.shape[1]
    w = bond_tension(length, rest_lengths, mu) / length
    full = np.zeros((3, 3))
    full[:dim, :dim] = np.einsum("b,ba,bc->ac", w, r, r) / box.volume
    return (float(full[0, 0]), float(full[1, 1]), float(full[2, 2]),
            float(full[0, 1]), float(full[0, 2]), float(full[1, 2]))


def bond_objective(network: Network, box: Box, mu: float = MU
                   ) -> tuple[Callable, Callable, Callable]:
    """``(fun, hess, change)`` of a central-force network at fixed ``box`` on flat positions
    (N*dim,): ``fun(x) -> (E, dE/dx)`` (energy, force units), ``hess(x)`` the exact sparse
    Hessian (energy/length^2) and ``change(x, step) -> (E(x + step) - E(x), its round-off)``
    by :func:`energy_change` (no difference of totals). The bond geometry of the last two
    positions seen is shared by the three (:func:`last_two`)."""
    shape = (network.n_nodes, network.dim)
    args = (box, network.bonds, network.rest_lengths, mu)
    geometry = last_two(lambda x: bond_geometry(x.reshape(shape), *args[:2]))
    pattern = HessianPattern(*shape, network.bonds)

    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        e, g = energy_and_gradient(x.reshape(shape), *args, geometry=geometry(x))
        return e, g.ravel()

    def hess(x: np.ndarray) -> sp.spmatrix:
        return pattern(hessian_blocks(x.reshape(shape), *args, geometry=geometry(x)))

    def change(x: np.ndarray, step: np.ndarray) -> tuple[float, float]:
        return energy_change(x.reshape(shape), *args[:3], step.reshape(shape), mu,
                             geometry=geometry(x))

    return fun, hess, change
