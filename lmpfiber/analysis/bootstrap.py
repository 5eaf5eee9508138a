"""Bootstrap errors over samples: seeds are resampled with replacement within each W.

A resampling unit is a seed of one system size (both shear directions of a network stay
together). :func:`bootstrap_units` hands the units of every W to :func:`scipy.stats.bootstrap`
as separate samples, which it resamples independently: a stratified bootstrap, so every
resample keeps the number of networks of each size. A size with a single seed cannot be
resampled; it enters every resample as it is (and contributes no spread).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import ParameterError, check_integer

#: Default number of bootstrap resamples.
N_RESAMPLES = 200
#: Default seed of the bootstrap generator (fixed: a report is deterministic).
SEED = 20200


@dataclass(frozen=True)
class Estimate:
    """A value with its bootstrap standard error (NaN where it cannot be resampled).

    ``low``/``high`` bound the 68 % percentile interval; ``failed`` counts resamples whose
    statistic was not finite (left out of the error).
    """

    value: float
    error: float
    low: float = float("nan")
    high: float = float("nan")
    failed: int = 0

    def as_dict(self) -> dict:
        """``{"value", "error", "low", "high"}`` as plain floats."""
        return {"value": float(self.value), "error": float(self.error),
                "low": float(self.low), "high": float(self.high)}


@dataclass(frozen=True)
class Units:
    """Resampling units: the W of each unit and the curve positions it holds."""

    W: np.ndarray
    rows: list[np.ndarray]

    def positions(self, ids: np.ndarray) -> np.ndarray:
        """Curve positions of the units ``ids`` (repeats kept, in order)."""
        if len(ids) == 0:
            return np.zeros(0, dtype=int)
        return np.concatenate([self.rows[int(i)] for i in ids])


def seed_units(keys: pd.DataFrame) -> Units:
    """Group curves (rows of ``keys``, with columns ``W`` and ``seed``) into units by
    (W, seed), in sorted order."""
    groups = keys.groupby(["W", "seed"], sort=True).indices
    names = sorted(groups)
    return Units(np.array([w for w, _ in names], dtype=int),
                 [np.asarray(groups[n], dtype=int) for n in names])


def bootstrap_units(units: Units, statistic: Callable[[np.ndarray], np.ndarray | float], *,
                    n_resamples: int = N_RESAMPLES, seed: int = SEED) -> list[Estimate]:
    """Bootstrap a (vector) statistic of the curves of resampled units.

    Parameters
    ----------
    units
        The resampling units (:func:`seed_units`).
    statistic
        Maps curve positions (an int array, repeats allowed) to a float or a 1-D array.
    n_resamples
        Number of resamples (>= 2).
    seed
        Seed of the resampling generator.

    Returns
    -------
    list of Estimate
        One per component of the statistic: its value on all units and its standard error.
    """
    n_resamples = check_integer("n_resamples", n_resamples, 2)
    ids = np.arange(len(units.W))
    if ids.size == 0:
        raise ParameterError("units", "there is no sample to bootstrap")
    value = np.atleast_1d(np.asarray(statistic(units.positions(ids)), dtype=float))
    free = [ids[units.W == w] for w in np.unique(units.W) if np.sum(units.W == w) > 1]
    fixed = [ids[units.W == w] for w in np.unique(units.W) if np.sum(units.W == w) == 1]
    if not free:
        return [Estimate(float(v), float("nan")) for v in value]

    def resampled(*groups):
        chosen = np.concatenate([np.asarray(g, dtype=int) for g in (*groups, *fixed)])
        return np.atleast_1d(np.asarray(statistic(units.positions(chosen)), dtype=float))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = stats.bootstrap(tuple(free), resampled, n_resamples=n_resamples,
                              vectorized=False, method="percentile", confidence_level=0.68,
                              rng=np.random.default_rng(seed))
    dist = np.atleast_2d(res.bootstrap_distribution)
    return [_estimate(v, d) for v, d in zip(value, dist)]


def _estimate(value: float, dist: np.ndarray) -> Estimate:
    good = dist[np.isfinite(dist)]
    failed = int(dist.size - good.size)
    if good.size < 2:
        return Estimate(float(value), float("nan"), failed=failed)
    low, high = np.percentile(good, [16, 84])
    return Estimate(float(value), float(np.std(good, ddof=1)), float(low), float(high), failed)
