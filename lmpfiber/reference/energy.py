"""Energy, gradient, Hessian and stress of harmonic bond networks (paper Eqs. 1 and 3).

Pure functions of ``(positions, box, bonds, rest_lengths, mu)``, valid in 2D and 3D:

positions     (N, dim) node coordinates (length units)
box           periodic :class:`~lmpfiber.network.Box`; bond vectors are its minimum images, so
              Lees-Edwards shear is the box tilt
bonds         (Nb, 2) node indices; the bond vector is r = r_j - r_i
rest_lengths  (Nb,) rest lengths l0 (length units)
mu            bond stretching modulus (energy / length)

A bond's energy is mu/2 (l - l0)^2 / l0, its tension t = mu (l - l0) / l0 (force units,
tension positive, :func:`lmpfiber.conventions.bond_tension`) and its stiffness mu / l0.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..conventions import MU, bond_tension
from ..network import Box


def bond_geometry(positions: np.ndarray, box: Box, bonds: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-image bond vectors r_j - r_i, shape (Nb, dim), and lengths l, shape (Nb,)."""
    pos = np.asarray(positions, dtype=float)
    r = box.minimum_image(pos[bonds[:, 1]] - pos[bonds[:, 0]])
    return r, np.linalg.norm(r, axis=1)


def _energy(length: np.ndarray, rest_lengths: np.ndarray, mu: float) -> float:
    return float(0.5 * mu * np.sum((length - rest_lengths) ** 2 / rest_lengths))


def _gradient(n_nodes: int, bonds: np.ndarray, r: np.ndarray, length: np.ndarray,
              rest_lengths: np.ndarray, mu: float) -> np.ndarray:
    f = (bond_tension(length, rest_lengths, mu) / length)[:, None] * r  # dE/dr_j of each bond
    grad = np.zeros((n_nodes, r.shape[1]))
    np.add.at(grad, bonds[:, 1], f)
    np.add.at(grad, bonds[:, 0], -f)
    return grad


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
                        rest_lengths: np.ndarray, mu: float = MU) -> tuple[float, np.ndarray]:
    """``(energy(...), gradient(...))`` from one pass over the bonds."""
    r, length = bond_geometry(positions, box, bonds)
    return (_energy(length, rest_lengths, mu),
            _gradient(len(positions), bonds, r, length, rest_lengths, mu))


#: Round-off allowance of an energy change, in units of its estimated round-off.
ROUND_OFF_ALLOWANCE = 64.0


def energy_change(positions: np.ndarray, box: Box, bonds: np.ndarray,
                  rest_lengths: np.ndarray, step: np.ndarray, mu: float = MU
                  ) -> tuple[float, float]:
    """Energy change E(x + step) - E(x) without the cancellation of subtracting two totals,
    and its round-off (energy units). ``step`` (N, dim) is a node displacement smaller than
    half a box period.

    Each bond's length change comes from its vector change dr = step_j - step_i as
    dl = dr . (2 r + dr) / (l + l'), its energy change as mu/(2 l0) dl (2 (l - l0) + dl). The
    difference of totals loses eps x (coordinate size) x sum |t| (W = 50, stressed sweep
    state: ~1e-17, the decrease of a Newton step at force 2-norm 1e-8), which this avoids.
    Its round-off, eps x sum (|t| |dr| + |dE_b|) (the first term from the dot product of a
    rotating bond), times :data:`ROUND_OFF_ALLOWANCE`."""
    r, length = bond_geometry(positions, box, bonds)
    s = np.asarray(step, dtype=float)
    dr = s[bonds[:, 1]] - s[bonds[:, 0]]
    new = np.linalg.norm(r + dr, axis=1)
    dl = np.einsum("ba,ba->b", dr, 2.0 * r + dr) / (length + new)
    stretch = length - rest_lengths
    de = 0.5 * mu / np.asarray(rest_lengths, dtype=float) * dl * (2.0 * stretch + dl)
    tension = np.abs(bond_tension(length, rest_lengths, mu))
    scale = np.sum(tension * np.linalg.norm(dr, axis=1) + np.abs(de))
    return float(de.sum()), ROUND_OFF_ALLOWANCE * float(np.finfo(float).eps) * float(scale)


def hessian(positions: np.ndarray, box: Box, bonds: np.ndarray, rest_lengths: np.ndarray,
            mu: float = MU) -> sp.csr_matrix:
    """Exact Hessian d2E/dx dx, sparse (N*dim, N*dim), rows/columns in ``x.ravel()`` order.

    Each bond contributes the block k = (mu/l0) n n^T + (t/l) (I - n n^T), n = r/l, with
    +k on the (i,i) and (j,j) blocks and -k on (i,j) and (j,i) (energy / length^2).
    """
    n_nodes, dim = np.shape(positions)
    r, length = bond_geometry(positions, box, bonds)
    n = r / length[:, None]
    nn = n[:, :, None] * n[:, None, :]
    stiffness = mu / np.asarray(rest_lengths, dtype=float)
    t_over_l = bond_tension(length, rest_lengths, mu) / length
    k = stiffness[:, None, None] * nn + t_over_l[:, None, None] * (np.eye(dim) - nn)
    comp = np.arange(dim)
    dof_i = bonds[:, 0, None] * dim + comp                              # (Nb, dim)
    dof_j = bonds[:, 1, None] * dim + comp
    rows, cols, vals = [], [], []
    for a, b, sign in ((dof_i, dof_i, 1.0), (dof_j, dof_j, 1.0),
                       (dof_i, dof_j, -1.0), (dof_j, dof_i, -1.0)):
        rows.append(np.broadcast_to(a[:, :, None], k.shape).ravel())
        cols.append(np.broadcast_to(b[:, None, :], k.shape).ravel())
        vals.append(sign * k.ravel())
    size = n_nodes * dim
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(size, size)).tocsr()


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
