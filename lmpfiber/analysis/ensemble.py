"""Ensemble averages at equal excess strain and the self-averaging of paper Fig. 5.

The relative variance of an observable X over the samples of one size is
R_V(X) = V(X) / <X>^2 with V(X) = <X^2> - <X>^2 (paper Sec. III). Strong self-averaging
off criticality is R_V ~ W^-d (Fig. 5b); at the critical strain the paper finds weak
self-averaging, R_V ~ W^-a with 0 < a < d, a close to f/nu (Fig. 5a, computed where
|Dgamma| W^(1/nu) ~ 1), and V(gamma_c) ~ W^-2 (Fig. 5a inset).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from MDAnalysis.analysis.results import Results

from .bootstrap import N_RESAMPLES, SEED, bootstrap_units, seed_units
from .powerlaw import fit_power_law
from .table import Curves, curves

#: Observables of Fig. 5 (the table's column and the sign rule: stress times direction).
SELF_AVERAGING = ("energy", "sigma", "K")
#: Default |Dgamma| of the off-critical relative variance (the end of the sweep).
OFF_CRITICAL = 1.0


@dataclass(frozen=True)
class Mean:
    """Ensemble mean over curves of one group, bin by bin: mean, standard error, count."""

    mean: np.ndarray
    sem: np.ndarray
    n: np.ndarray


def ensemble_mean(c: Curves, positions: np.ndarray | None = None, by: str = "W",
                  min_count: int = 1) -> dict[float, Mean]:
    """Mean of the curves at ``positions`` (default all) grouped by the key column ``by``.

    Bins with fewer than ``min_count`` curves are NaN; the standard error is NaN with one.
    """
    sub = c if positions is None else c.take(positions)
    out = {}
    for label in np.unique(sub.keys[by].to_numpy()):
        vals = sub.values[sub.keys[by].to_numpy() == label]
        n = np.isfinite(vals).sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(n >= max(min_count, 1), np.nansum(vals, axis=0) / n, np.nan)
            sq = np.nansum((vals - mean) ** 2, axis=0)
            sem = np.where(n > 1, np.sqrt(sq / np.maximum(n - 1, 1) / n), np.nan)
        out[label.item()] = Mean(mean, sem, n)
    return out


def coarse_grain(excess: np.ndarray, m: Mean, width: int = 2) -> tuple[np.ndarray, Mean]:
    """Average every ``width`` adjacent bins (paper Fig. A5b: pairs of points of the ensemble
    mean of dGamma); excess is their geometric mean, errors add in quadrature."""
    n = (len(excess) // width) * width
    if width <= 1 or n == 0:
        return np.asarray(excess), m
    shape = (-1, width)
    x = np.exp(np.log(np.abs(excess[:n])).reshape(shape).mean(axis=1)) * np.sign(excess[:n:width])
    mean = m.mean[:n].reshape(shape).mean(axis=1)
    sem = np.sqrt(np.sum(m.sem[:n].reshape(shape) ** 2, axis=1)) / width
    return x, Mean(mean, sem, m.n[:n].reshape(shape).min(axis=1))


def relative_variance(values: np.ndarray) -> float:
    """R_V = V / <X>^2 of the finite ``values`` (population variance, paper Sec. III)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 2 or np.mean(v) == 0:
        return float("nan")
    return float(np.var(v) / np.mean(v) ** 2)


def nearest_bin(excess: np.ndarray, target: float) -> int:
    """Index of the bin of positive ``excess`` closest to ``target`` on a log scale."""
    return int(np.argmin(np.abs(np.log(np.abs(excess)) - np.log(target))))


class SelfAveraging:
    """R_V of E, sigma and K versus W at the critical point and off criticality (Fig. 5).

    Parameters
    ----------
    sweep : pandas.DataFrame
        Central-force sweep states (:func:`lmpfiber.analysis.table.sweeps`).
    nu : float
        Correlation-length exponent: the "critical" bin of size W is |Dgamma| = W^(-1/nu).
    off_critical : float
        |Dgamma| of the off-critical bin.

    After :meth:`run`, ``results`` holds ``by_W`` (a DataFrame: W, excess_c, RV_<X>_c,
    RV_<X>_off per observable) and ``exponents`` (name -> Estimate of a in R_V ~ W^-a).
    """

    def __init__(self, sweep: pd.DataFrame, nu: float, off_critical: float = OFF_CRITICAL):
        self.columns = [c for c in SELF_AVERAGING if c in sweep and sweep[c].notna().any()]
        frame = sweep.assign(sigma=sweep["sigma"] * sweep["direction"]) if "sigma" in sweep \
            else sweep
        self.curves = {c: curves(frame, c) for c in self.columns}
        self.nu, self.off_critical = nu, off_critical
        self.results = Results()

    def _table(self, positions: np.ndarray | None = None) -> pd.DataFrame:
        rows = []
        for col, c in self.curves.items():
            sub = c if positions is None else c.take(positions)
            for W in np.unique(sub.keys["W"]):
                vals = sub.values[sub.keys["W"].to_numpy() == W]
                crit = nearest_bin(c.excess, W ** (-1.0 / self.nu))
                off = nearest_bin(c.excess, self.off_critical)
                rows.append({"W": int(W), "observable": col, "excess_c": c.excess[crit],
                             "RV_c": relative_variance(vals[:, crit]),
                             "RV_off": relative_variance(vals[:, off])})
        return pd.DataFrame(rows)

    def _exponents(self, positions: np.ndarray | None = None) -> np.ndarray:
        t = self._table(positions)
        out = []
        for col in self.columns:
            part = t[t["observable"] == col]
            for key in ("RV_c", "RV_off"):
                out.append(-fit_power_law(part["W"], part[key], min_points=2)[0])
        return np.array(out)

    def run(self, n_resamples: int = N_RESAMPLES, seed: int = SEED) -> "SelfAveraging":
        """Compute the relative variances and their W exponents with bootstrap errors."""
        self.results.by_W = self._table()
        names = [f"{col}_{key}" for col in self.columns for key in ("critical", "off")]
        self.results.exponents = {}
        if self.columns:
            keys = self.curves[self.columns[0]].keys
            est = bootstrap_units(seed_units(keys), self._exponents, n_resamples=n_resamples,
                                  seed=seed)
            self.results.exponents = dict(zip(names, est))
        return self
