"""Sparse L D L^T factorizations of shifted Hessians for the trust-region Newton.

qdldl (no pivoting, AMD fill-reducing order) factors H + s I; the pivot signs give the inertia
(Sylvester), so a factorization also tells whether H + s I is positive definite.
"""

from __future__ import annotations

import threading
from typing import Callable

import numpy as np
import qdldl
import scipy.sparse as sp

from ..errors import ConvergenceError
from .tally import counted_factorization


class Factorizations:
    """L D L^T factorizations (qdldl, no pivoting, AMD fill-reducing order) of symmetric
    matrices with one sparsity pattern, given in canonical CSR (sorted, no duplicates); qdldl
    factors their upper triangle in CSC, every diagonal entry stored. The ordering, the
    symbolic analysis and the map from the CSR entries to that upper triangle are made once
    per pattern (and solver slot); each later factorization is numeric only
    (``docs/notes/qdldl-factorization-2026-12-15.md``).

    Two solver slots, so that a positive definite factorization can be kept while other
    shifts are tried; every factorization has a token, and a solver is valid only while its
    slot still holds the factorization of that token (:meth:`valid`). One instance per pattern
    and thread is reused (:meth:`of`): a polish and the next share their analysis."""

    _cache = threading.local()
    #: Does a polish's first shift search start from the exponent the last one found
    #: (:meth:`ShiftedHessian.start`)? The same shift either way; off for qdldl, so that the
    #: 2D path makes the factorizations it made before.
    REMEMBER_START = False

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
        #: exponent where the next first shift search starts (``REMEMBER_START``)
        self.start_exponent = 0

    @classmethod
    def of(cls, matrix: sp.csr_matrix) -> "Factorizations":
        """The factorizations of canonical CSR ``matrix``'s pattern in this thread (a new
        instance when the pattern is not the last one seen)."""
        last = getattr(cls._cache, "last", None)
        if (type(last) is not cls or last.shape != matrix.shape
                or not all(np.array_equal(a, b)
                           for a, b in zip(last._csr, (matrix.indptr, matrix.indices)))):
            last = cls._cache.last = cls(matrix)
        return last

    @classmethod
    def clear(cls) -> None:
        """Forget this thread's analysis: the next :meth:`of` analyses its pattern anew."""
        cls._cache.last = None

    def upper(self, data: np.ndarray) -> np.ndarray:
        """The upper-CSC data of the matrix with CSR ``data`` on this pattern (a new array)."""
        return np.append(data, 0.0)[self._take]

    def factor(self, data: np.ndarray, keep: int | None
               ) -> tuple[int, Callable[[np.ndarray], np.ndarray]] | None:
        """(token, solver b -> M^-1 b) of the matrix M with upper-CSC ``data`` on this
        pattern if M is positive definite, else None. The slot of token ``keep`` is left as
        it is. Each call is counted in :func:`lmpfiber.solvers.tally.tally`."""
        slot = 1 if keep is not None and self._tokens[0] == keep else 0
        self._count += 1
        self._tokens[slot] = self._count
        with counted_factorization():
            solve = self._numeric(slot, data)
        return None if solve is None else (self._count, solve)

    def _numeric(self, slot: int, data: np.ndarray) -> Callable[[np.ndarray], np.ndarray] | None:
        """qdldl's L D L^T of the matrix with ``data`` in solver slot ``slot``: its solver if
        all pivots are positive (by Sylvester's law of inertia the pivot signs are the
        eigenvalue signs), else None."""
        m = sp.csc_matrix((data, self.indices, self.indptr), shape=self.shape)
        solver = self._solvers[slot]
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
        return solver.solve

    def valid(self, token: int) -> bool:
        """Does a slot still hold the factorization of ``token``?"""
        return token in self._tokens


class ShiftedHessian:
    """H + s I for one Hessian H, factored by ``backend`` (:class:`Factorizations`, qdldl, or
    :class:`~lmpfiber.solvers.supernodal.SupernodalFactorizations`; the analysis of the
    pattern is shared by all Hessians of the network). The smallest positive definite shift
    (>= the floor, the floor times 8^k) is searched once per Hessian and kept."""

    def __init__(self, h: sp.spmatrix, shift_floor: float,
                 backend: type[Factorizations] = Factorizations):
        h = h.tocsr()
        if not h.has_canonical_format:  # sorted, each entry once (qdldl keeps one of duplicates)
            h = h.copy()
            h.sum_duplicates()
        self.matrix = h
        self.shift_floor = shift_floor
        self._ldl = backend.of(h)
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
        :meth:`positive_definite`. Without a hint (a polish's first step) a backend that
        remembers the start (``REMEMBER_START``) searches from the exponent the last first
        step found: the first state of an attempt needs k = 3..7, later ones k = 0
        (``docs/notes/3d-relaxation-2026-12-21.md``)."""
        if hint is not None and (self._pd is None or hint > self._pd[0]):
            for _ in range(3):  # a hint below the positive definite range: 2x, 4x, 8x
                if (solve := self.factor(hint)) is not None:
                    return hint, solve
                hint *= 2.0
        if hint is None and self._pd is None and self._ldl.REMEMBER_START:
            self._search_from(self._ldl.start_exponent)
        return self.positive_definite()

    def _search_from(self, k: int) -> None:
        """The smallest positive definite shift floor 8^k, searched from exponent ``k`` (up
        while not positive definite, else down while it is), remembered as the next search's
        start: the shift the search from the floor finds (definiteness grows with the shift)."""
        first = k
        while k < 64 and (solve := self.factor(self.shift_floor * 8.0 ** k)) is None:
            k += 1
        while k < 64:
            self._pd = self.shift_floor * 8.0 ** k, solve, self._last[2]  # kept while k - 1 is
            if k == 0 or k > first or (solve := self.factor(self.shift_floor * 8.0 ** (k - 1))
                                       ) is None:                         # tried
                break
            k -= 1
        self._ldl.start_exponent = min(k, 63)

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
