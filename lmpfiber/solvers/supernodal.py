"""Supernodal sparse Cholesky (CHOLMOD, through the ``cvxopt`` wheel) of shifted Hessians.

The 3D backend of :class:`~lmpfiber.solvers.factorization.ShiftedHessian`. A 3D network's
Hessian fills in ~13x more than a 2D one of as many degrees of freedom, and qdldl's up-looking
L D L^T, column by column, has no dense kernels: on the 3D W = 20 packing (19 182 degrees of
freedom, nnz(L) 2.2 M) one numeric factorization costs 1.3-1.6 s with qdldl and 0.16-0.27 s
with CHOLMOD's supernodal L L^T, which works on dense blocks with BLAS; on 2D networks up to
W = 200 the two cost the same (``docs/notes/3d-relaxation-2026-12-21.md``). L L^T exists
exactly when the matrix is positive definite, so a failed factorization answers the
trust-region search's question as qdldl's pivot signs do.
"""

from __future__ import annotations

import threading
from typing import Callable

import numpy as np
import scipy.sparse as sp

from .factorization import Factorizations


class SupernodalFactorizations(Factorizations):
    """:class:`Factorizations` (the same pattern map, slots and tokens) whose numeric step is
    CHOLMOD's supernodal L L^T of the upper triangle, in CHOLMOD's own fill-reducing order;
    the symbolic analysis is made once per pattern and solver slot."""

    _cache = threading.local()
    REMEMBER_START = True

    def __init__(self, pattern: sp.csr_matrix):
        super().__init__(pattern)
        from cvxopt import matrix, spmatrix
        n = self.shape[0]
        cols = np.repeat(np.arange(n), np.diff(self.indptr))
        self._matrix = spmatrix(matrix(np.ones(len(self.indices))),
                                matrix(self.indices.astype(np.int64)),
                                matrix(cols.astype(np.int64)), (n, n))
        ccs = self._matrix.CCS
        if not (np.array_equal(np.asarray(ccs[0]).ravel(), self.indptr)
                and np.array_equal(np.asarray(ccs[1]).ravel(), self.indices)):
            raise AssertionError("cvxopt's CCS order differs from the upper-CSC pattern")

    def _numeric(self, slot: int, data: np.ndarray) -> Callable[[np.ndarray], np.ndarray] | None:
        """CHOLMOD's supernodal L L^T of the matrix with upper-CSC ``data`` in slot ``slot``:
        its solver if the matrix is positive definite (the factorization exists), else
        None."""
        from cvxopt import cholmod, matrix
        if not np.isfinite(data).all():
            return None
        self._matrix.V = matrix(np.ascontiguousarray(data, dtype=float))
        factor = self._solvers[slot]
        if factor is None:
            before = dict(cholmod.options)
            cholmod.options["supernodal"] = 2  # CHOLMOD_SUPERNODAL (1, its default, is auto)
            try:
                factor = self._solvers[slot] = cholmod.symbolic(self._matrix, uplo="U")
            finally:
                cholmod.options.clear()
                cholmod.options.update(before)
        try:
            cholmod.numeric(self._matrix, factor)
        except ArithmeticError:  # a pivot <= 0: not positive definite
            return None
        return _solver(factor, self.shape[0])


def _solver(factor, n: int) -> Callable[[np.ndarray], np.ndarray]:
    """b -> M^-1 b by CHOLMOD's ``factor`` of M, for b of shape (n,) or (n, k)."""
    from cvxopt import cholmod, matrix

    def solve(b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        x = matrix(np.array(b.reshape(n, -1), dtype=float, order="F"))
        cholmod.solve(factor, x)
        return np.array(x).reshape(b.shape)

    return solve
