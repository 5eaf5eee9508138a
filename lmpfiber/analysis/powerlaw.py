"""Power laws y = A x^s fitted as straight lines in log-log, and the strain windows.

The size-dependent window of the critical regime is 1 < |Dgamma| W^(1/nu) < 30 (paper Sec. III
and Fig. A9: below 1 the correlation length exceeds the system, "finite-size dominated"); the
fixed window of Fig. A9 is 0.055 <= |Dgamma| <= 1.0 for every size.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import ParameterError

#: Size-dependent window of the critical regime, in x = |Dgamma| W^(1/nu) (paper Fig. A9).
SIZE_WINDOW = (1.0, 30.0)
#: Fixed strain window of paper Fig. A9, in |Dgamma|.
FIXED_WINDOW = (0.055, 1.0)
#: Fewest points of a power-law fit.
MIN_POINTS = 3


def fit_power_law(x: np.ndarray, y: np.ndarray, *,
                  min_points: int = MIN_POINTS) -> tuple[float, float]:
    """Exponent s and amplitude A of y = A x^s by least squares in (log x, log y).

    Points with non-positive or non-finite x or y are left out; (NaN, NaN) if fewer than
    ``min_points`` remain or all x coincide (a trend across sizes may use two points).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if ok.sum() < max(min_points, 2) or np.ptp(np.log(x[ok])) == 0:
        return float("nan"), float("nan")
    slope, intercept = np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)
    return float(slope), float(np.exp(intercept))


def row_slopes(log_x: np.ndarray, y: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Least-squares slope of log y against ``log_x`` in each row of ``y`` over ``mask``.

    Parameters
    ----------
    log_x
        Shape (n_bins,) or (n_rows, n_bins).
    y
        Shape (n_rows, n_bins); non-positive and NaN entries are left out.
    mask
        Boolean, broadcastable to ``y``: the window of each row.

    Returns
    -------
    numpy.ndarray
        Shape (n_rows,): the exponents, NaN where fewer than :data:`MIN_POINTS` points remain.
    """
    y = np.asarray(y, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        log_y = np.log(np.where(y > 0, y, np.nan))
    ok = np.broadcast_to(mask, y.shape) & np.isfinite(log_y)
    lx = np.broadcast_to(log_x, y.shape)
    n = ok.sum(axis=1)
    sx = np.where(ok, lx, 0).sum(axis=1)
    sy = np.where(ok, log_y, 0).sum(axis=1)
    sxx = np.where(ok, lx ** 2, 0).sum(axis=1)
    sxy = np.where(ok, lx * log_y, 0).sum(axis=1)
    den = n * sxx - sx ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = (n * sxy - sx * sy) / den
    return np.where((n >= MIN_POINTS) & (den > 1e-12 * np.maximum(n, 1) ** 2), slope, np.nan)


def amplitude(x: np.ndarray, y: np.ndarray, exponent: float) -> float:
    """A of y = A x^exponent through the geometric mean of the positive points (NaN if none):
    the line a figure draws with a fitted exponent."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if not ok.any() or not np.isfinite(exponent):
        return float("nan")
    return float(np.exp(np.mean(np.log(y[ok]) - exponent * np.log(x[ok]))))


def size_window(excess: np.ndarray, W: np.ndarray, nu: float,
                window: tuple[float, float] = SIZE_WINDOW) -> np.ndarray:
    """Boolean (n_rows, n_bins): lo < |Dgamma| W^(1/nu) < hi for rows of sizes ``W`` and bins
    ``excess``."""
    if not (np.isfinite(nu) and nu > 0):
        raise ParameterError("nu", f"must be a finite number > 0, got {nu!r}")
    x = np.abs(np.asarray(excess))[None, :] * np.asarray(W, dtype=float)[:, None] ** (1 / nu)
    return (x > window[0]) & (x < window[1])


def fixed_window(excess: np.ndarray, window: tuple[float, float] = FIXED_WINDOW) -> np.ndarray:
    """Boolean (n_bins,): lo <= |Dgamma| <= hi (the fixed window of paper Fig. A9)."""
    x = np.abs(np.asarray(excess))
    return (x >= window[0]) & (x <= window[1])


def pooled_exponent(excess: np.ndarray, means: dict[int, np.ndarray], nu: float,
                    window: tuple[float, float] = SIZE_WINDOW) -> float:
    """One power-law exponent of ensemble means of several sizes (``means[W]``, over the bins
    ``excess``), pooled over the points of every size inside its size-dependent window."""
    xs, ys = [], []
    for W, mean in means.items():
        inside = size_window(excess, np.array([W]), nu, window)[0]
        xs.append(np.abs(excess)[inside])
        ys.append(np.asarray(mean)[inside])
    if not xs:
        return float("nan")
    return fit_power_law(np.concatenate(xs), np.concatenate(ys))[0]



def nanmean(values: np.ndarray) -> float:
    """Mean of the finite entries of ``values``; NaN, without a warning, if there are none."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(np.mean(v)) if v.size else float("nan")
