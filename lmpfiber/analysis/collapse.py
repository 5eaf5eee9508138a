"""Data collapse by minimizing the Houdayer-Hartmann quality S.

Houdayer & Hartmann, Phys. Rev. B 70, 014418 (2004): every point (X, Y, dY) of a curve is
compared with the master curve estimated, at the same X, from the two points of every *other*
curve that bracket X (a weighted straight-line fit through them, with its error dY'):

    S = (1/N) sum (Y - Y')^2 / (dY^2 + dY'^2),

over the N points that some other curve brackets. S ~ 1 for a collapse within the errors and
grows as the curves fall apart. Scaled coordinates are logarithms (the scaling functions of
the paper are power laws over decades), so dY is a relative error. :func:`fit_collapse`
minimizes S over the scaling exponents with :func:`scipy.optimize.minimize` (Nelder-Mead, from
the best point of a coarse grid).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy import optimize

from ..errors import ParameterError

#: Floor of the relative error of a point (a curve of one sample has no spread).
REL_ERROR_FLOOR = 1e-3


@dataclass(frozen=True)
class Scaled:
    """One curve in scaled coordinates: X ascending, Y, and the error dY of Y."""

    X: np.ndarray
    Y: np.ndarray
    dY: np.ndarray


def log_curve(x: np.ndarray, y: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, ...]:
    """(log x, log y, relative error) of the points with x > 0, y > 0 (the relative error is
    dy / y, at least :data:`REL_ERROR_FLOOR`, where dy is NaN or zero)."""
    x, y, dy = (np.asarray(a, dtype=float) for a in (x, y, dy))
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    rel = np.where(np.isfinite(dy[ok]) & (dy[ok] > 0), dy[ok] / y[ok], 0.0)
    return np.log(x[ok]), np.log(y[ok]), np.maximum(rel, REL_ERROR_FLOOR)


def scaled(X: np.ndarray, Y: np.ndarray, dY: np.ndarray) -> Scaled:
    """A :class:`Scaled` curve with its points sorted by X."""
    order = np.argsort(X, kind="stable")
    return Scaled(np.asarray(X)[order], np.asarray(Y)[order], np.asarray(dY)[order])


def houdayer_hartmann(curves: Sequence[Scaled]) -> float:
    """The collapse quality S of ``curves`` (inf if no point is bracketed by another curve)."""
    if len(curves) < 2:
        raise ParameterError("curves", f"a collapse needs two curves or more, got {len(curves)}")
    X = np.concatenate([c.X for c in curves])
    Y = np.concatenate([c.Y for c in curves])
    dY = np.concatenate([c.dY for c in curves])
    owner = np.concatenate([np.full(len(c.X), i) for i, c in enumerate(curves)])
    sums = np.zeros((5, X.size))
    for j, other in enumerate(curves):
        if other.X.size < 2:
            continue
        k = np.searchsorted(other.X, X)
        ok = (k > 0) & (k < other.X.size) & (owner != j)
        for idx in (k[ok] - 1, k[ok]):
            w = 1.0 / other.dY[idx] ** 2
            u = other.X[idx] - X[ok]
            v = other.Y[idx]
            sums[:, ok] += np.stack([w, w * u, w * v, w * u * u, w * u * v])
    k0, kx, ky, kxx, kxy = sums
    det = k0 * kxx - kx ** 2
    use = (k0 > 0) & (det > 1e-12 * np.maximum(k0 * kxx, 1e-300))
    if not use.any():
        return float("inf")
    master = (kxx[use] * ky[use] - kx[use] * kxy[use]) / det[use]
    var = kxx[use] / det[use]
    return float(np.mean((Y[use] - master) ** 2 / (dY[use] ** 2 + var)))


def fit_collapse(objective: Callable[[np.ndarray], float], grid: Sequence[Sequence[float]],
                 bounds: Sequence[tuple[float, float]]) -> tuple[np.ndarray, float]:
    """Minimize a collapse quality over exponents.

    Parameters
    ----------
    objective
        Maps a parameter vector to S (:func:`houdayer_hartmann` of the scaled curves).
    grid
        Start candidates; the best one starts Nelder-Mead.
    bounds
        (low, high) of each parameter.

    Returns
    -------
    (numpy.ndarray, float)
        The best parameters and their S.
    """
    starts = [np.asarray(g, dtype=float) for g in grid]
    if not starts:
        raise ParameterError("grid", "needs at least one start point")
    values = [objective(s) for s in starts]
    x0 = starts[int(np.argmin(values))]
    span = np.array([hi - lo for lo, hi in bounds])
    simplex = [x0] + [x0 + 0.05 * span * np.eye(len(x0))[i] for i in range(len(x0))]
    simplex = np.clip(simplex, [lo for lo, _ in bounds], [hi for _, hi in bounds])
    res = optimize.minimize(objective, x0, method="Nelder-Mead", bounds=bounds,
                            options={"initial_simplex": simplex, "xatol": 1e-4,
                                     "fatol": 1e-6, "maxiter": 4000})
    best = res.x if res.fun <= min(values) else x0
    return np.asarray(best, dtype=float), float(min(res.fun, min(values)))


def product_grid(*axes: Sequence[float]) -> list[list[float]]:
    """All combinations of the values of each axis (a start grid for :func:`fit_collapse`)."""
    mesh = np.meshgrid(*[np.asarray(a, dtype=float) for a in axes], indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1).tolist()
