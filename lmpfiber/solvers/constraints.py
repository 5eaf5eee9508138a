"""The bond-length constraints of a floppy network under simple shear, and their linear algebra.

A central-force network at strain gamma is *floppy* where every bond is at its rest length:
F(x, gamma) = l(x, gamma) - l0 = 0 (Nb equations on the N dim node coordinates x). Below
gamma_c the zero set S of F is a manifold of floppy states; gamma_c is where the branch the
sample is on ends (:mod:`.fold`).

Convention (the engines' ``change_box ... remap``): a strain step dgamma moves every node
affinely, x_m += dgamma x_a (m the displaced axis, a the gradient axis:
:data:`lmpfiber.physics.conventions.SHEAR_TILT`), and a displacement u is measured from that
affine image. So a bond vector r = x_j - x_i becomes S(dgamma) (r + u_j - u_i) with
S = 1 + dgamma e_m e_a^T, and

* the rigidity matrix R = dl/du (Nb x N dim): +n on node j, -n on node i, n = r / l;
* dl/dgamma = n_m r_a =: ``a``, whose product with tensions t is the virial: t . a = V sigma_ma;
* the second derivatives (:func:`second_derivatives`): d2l/du2 = (1 - n n^T) / l,
  d2l/du dgamma = n_m e_a + n_a (e_m - n_m n), d2l/dgamma2 = r_a^2 (1 - n_m^2) / l.

The *minimum-norm* solution of R u = b is u = R^T (R R^T)^+ b; :class:`MinimumNorm` factors
R R^T + delta 1 by a sparse L D L^T (qdldl, AMD order, the symbolic analysis once per network)
and refines the solution against R. The regularization delta only reaches the left null space
of R (states of self-stress), which R^T annihilates, so u is the minimum-norm solution for
every consistent b, and near a fold it grows as 1 / (smallest singular value) as it should.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import qdldl
import scipy.sparse as sp

from ..physics.conventions import SHEAR_TILT
from ..physics.network import Box, Network
from ..physics.shear import strained_box


def affine(x: np.ndarray, dgamma: float, dim: int) -> np.ndarray:
    """Flat positions (N dim,) sheared affinely by ``dgamma``: x_m += dgamma x_a."""
    _, m, a = SHEAR_TILT[dim]
    y = np.array(x, dtype=float).reshape(-1, dim)
    y[:, m] += dgamma * y[:, a]
    return y.ravel()


class UpperPattern:
    """A fixed sparsity pattern of the upper triangle of a symmetric n x n matrix, from entry
    coordinates with repeats (row <= col): :meth:`matrix` sums values given per coordinate
    into the CSC matrix (sorted indices) that qdldl factors."""

    def __init__(self, rows: np.ndarray, cols: np.ndarray, n: int):
        keys, index = np.unique(np.asarray(cols, np.int64) * n + np.asarray(rows, np.int64),
                                return_inverse=True)
        self.n = n
        self._index = index.ravel()
        self._rows = (keys % n).astype(np.int32)
        self._indptr = np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int32)

    def matrix(self, values: np.ndarray) -> sp.csc_matrix:
        data = np.bincount(self._index, weights=values, minlength=len(self._rows))
        return sp.csc_matrix((data, self._rows, self._indptr), shape=(self.n, self.n))


class Factor:
    """L D L^T (qdldl: no pivoting, AMD order) of symmetric quasi-definite matrices with one
    :class:`UpperPattern`; the ordering and symbolic analysis once, then numeric updates.
    ``inertia``: the number of negative pivots of the last factorization (Sylvester)."""

    def __init__(self, pattern: UpperPattern):
        self.pattern = pattern
        self._solver = None
        self.negative = 0

    def factor(self, values: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        m = self.pattern.matrix(values)
        if self._solver is None:
            self._solver = qdldl.Solver(m, upper=True)
        else:
            self._solver.update(m, upper=True)
        d = self._solver.factors()[1]
        self.negative = int(np.count_nonzero(d < 0))
        return self._solver.solve


class BondConstraints:
    """F(x, gamma) = l - l0 of ``network`` (module docstring) on flat positions x (N dim,),
    with the rigidity matrix and the second derivatives of the bond lengths."""

    def __init__(self, network: Network):
        self.network = network
        self.dim = network.dim
        _, self.moved, self.across = SHEAR_TILT[self.dim]
        self.bonds = network.bonds
        self.rest = np.asarray(network.rest_lengths, dtype=float)
        nb, d = network.n_bonds, self.dim
        self.size = network.n_nodes * d
        # R in CSR, 2 dim entries per row: node i's coordinates, then node j's
        self._cols = np.concatenate([self.bonds[:, :1] * d + np.arange(d),
                                     self.bonds[:, 1:] * d + np.arange(d)], axis=1).ravel()
        self._indptr = np.arange(0, 2 * d * nb + 1, 2 * d)
        # R R^T: pairs of bond ends at one node (b <= c, b = c once per end) and their signs
        self._pair_b, self._pair_c, self._pair_sign = _end_pairs(self.bonds, network.n_nodes)
        self.gram_pattern = UpperPattern(self._pair_b, self._pair_c, nb)
        self.gram_diagonal = self._pair_b == self._pair_c

    def box(self, gamma: float) -> Box:
        return strained_box(self.network.box, gamma)

    def geometry(self, x: np.ndarray, gamma: float) -> tuple[np.ndarray, np.ndarray]:
        """Bond vectors (Nb, dim) and lengths (Nb,) at flat positions x and strain gamma."""
        pos = np.asarray(x, dtype=float).reshape(-1, self.dim)
        r = self.box(gamma).minimum_image(pos[self.bonds[:, 1]] - pos[self.bonds[:, 0]])
        return r, np.linalg.norm(r, axis=1)

    def residual(self, x: np.ndarray, gamma: float) -> np.ndarray:
        """F = l - l0 (length units)."""
        return self.geometry(x, gamma)[1] - self.rest

    def rigidity(self, r: np.ndarray, length: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
        """(R, a): the rigidity matrix dl/du (CSR, Nb x N dim) and dl/dgamma (Nb,)."""
        n = r / length[:, None]
        data = np.concatenate([-n, n], axis=1).ravel()
        R = sp.csr_matrix((data, self._cols, self._indptr), shape=(len(n), self.size))
        return R, n[:, self.moved] * r[:, self.across]

    def gram(self, r: np.ndarray, length: np.ndarray) -> np.ndarray:
        """Values of R R^T on :attr:`gram_pattern` (per pair of bonds sharing a node)."""
        n = r / length[:, None]
        return self._pair_sign * np.einsum("pa,pa->p", n[self._pair_b], n[self._pair_c])

    def second_derivatives(self, r: np.ndarray, length: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per bond: d2l/du2 (Nb, dim, dim), d2l/du dgamma (Nb, dim), d2l/dgamma2 (Nb,)."""
        n = r / length[:, None]
        m, a = self.moved, self.across
        eye = np.eye(self.dim)
        uu = (eye - n[:, :, None] * n[:, None, :]) / length[:, None, None]
        ug = n[:, m, None] * eye[a] + n[:, a, None] * (eye[m] - n[:, m, None] * n)
        gg = r[:, a] ** 2 * (1.0 - n[:, m] ** 2) / length
        return uu, ug, gg


def _end_pairs(bonds: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (b, c), b <= c, of bond ends at a common node, and the product of their
    signs (-1 at node i, +1 at node j): the entries of R R^T, n_b . n_c times the sign."""
    nb = len(bonds)
    node = np.concatenate([bonds[:, 0], bonds[:, 1]])
    bond = np.concatenate([np.arange(nb), np.arange(nb)])
    sign = np.concatenate([-np.ones(nb), np.ones(nb)])
    order = np.argsort(node, kind="stable")
    node, bond, sign = node[order], bond[order], sign[order]
    counts = np.bincount(node, minlength=n_nodes)
    start = np.concatenate([[0], np.cumsum(counts)])[:-1]
    found = []
    for k in np.unique(counts[counts > 0]):
        rows = start[counts == k][:, None] + np.arange(k)         # (nodes, k) ends
        b, c = bond[rows][:, :, None], bond[rows][:, None, :]
        s = sign[rows][:, :, None] * sign[rows][:, None, :]
        b, c, s = (np.broadcast_to(v, (len(rows), k, k)).ravel() for v in (b, c, s))
        keep = b <= c
        found.append((b[keep], c[keep], s[keep]))
    return tuple(np.concatenate(v) for v in zip(*found))


class MinimumNorm:
    """Minimum-norm solutions u = R^T (R R^T + delta 1)^-1 b of R u = b at one state
    (module docstring), with ``refine`` steps of iterative refinement against R."""

    def __init__(self, constraints: BondConstraints, delta: float = 1e-12, refine: int = 2):
        self.c = constraints
        self.delta = delta
        self.refine = refine
        self._factor = Factor(constraints.gram_pattern)
        self.R: sp.csr_matrix | None = None

    def at(self, r: np.ndarray, length: np.ndarray) -> np.ndarray:
        """Factor at the state with bond vectors r, lengths l; returns a = dl/dgamma."""
        self.R, a = self.c.rigidity(r, length)
        values = self.c.gram(r, length) + self.delta * self.c.gram_diagonal
        self._solve = self._factor.factor(values)
        return a

    def multipliers(self, b: np.ndarray) -> np.ndarray:
        """y with R R^T y = b (regularized, refined): the bond-space solution."""
        y = self._solve(b)
        for _ in range(self.refine):
            y = y + self._solve(b - self.R @ (self.R.T @ y) - self.delta * y)
        return y

    def solve(self, b: np.ndarray) -> np.ndarray:
        """u = R^T y (N dim,): the minimum-norm u with R u = b."""
        return self.R.T @ self.multipliers(b)
