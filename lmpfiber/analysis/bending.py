"""The exponent phi of bend-stabilized networks and the Widom collapse (paper Eq. 7, Fig. A13).

With a bending rigidity kappa, K = |Dgamma|^f G_+-(kappa / |Dgamma|^phi). Below gamma_c, in the
bend-dominated regime kappa / |Dgamma|^phi << 1, K ~ kappa |Dgamma|^(f - phi): the paper fits
that power law per sample and takes phi = f - slope with f of the central-force networks
(the ensemble f, or the sample's own f), leaving out the finite-size-dominated points with
|Dgamma| W^(1/nu) < 1. :class:`BendingScaling` does the same, the bend-dominated window
kappa / |Dgamma|^phi < y_max found self-consistently with phi, and also fits phi by minimizing
the Houdayer-Hartmann quality of the Widom collapse of the ensemble means below gamma_c
(K / |Dgamma|^f against kappa / |Dgamma|^phi, one curve per (kappa, W)).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from MDAnalysis.analysis.results import Results

from .bootstrap import N_RESAMPLES, SEED, Estimate, bootstrap_units, seed_units
from .collapse import fit_collapse, houdayer_hartmann, log_curve, scaled
from .ensemble import ensemble_mean
from .powerlaw import nanmean, row_slopes
from .table import Curves, curves

#: Upper bound of kappa / |Dgamma|^phi of the bend-dominated window.
Y_MAX = 0.1
#: Bounds and start grid of phi in the Widom collapse.
PHI_BOUNDS = (0.5, 8.0)
PHI_GRID = np.linspace(1.0, 5.0, 17)


class BendingScaling:
    """phi from bend-stabilized sweeps (kappa > 0) of one system.

    Parameters
    ----------
    rows : pandas.DataFrame
        States of bend-stabilized samples (:func:`lmpfiber.analysis.table.sweeps` with
        ``bending=True``), both sides of gamma_c, with ``K``.
    f : Estimate
        The central-force stiffness exponent (its error enters phi's in quadrature).
    nu : float
        Correlation-length exponent of the finite-size cut |Dgamma| W^(1/nu) >= 1.
    per_curve_f : pandas.DataFrame, optional
        f of each central-force curve (``W``, ``seed``, ``direction``, ``f_size``) for phi with
        the sample's own f.

    After :meth:`run`, ``results`` holds the Estimates ``phi``, ``phi_own_f``,
    ``phi_collapse`` and ``phi_minus_f`` (-<slope>, free of f's error), ``S_widom`` (the
    collapse quality), ``per_curve`` (slope and phi of every curve) and ``curves`` (the
    binned K).
    """

    def __init__(self, rows: pd.DataFrame, f: Estimate, nu: float,
                 per_curve_f: pd.DataFrame | None = None, y_max: float = Y_MAX):
        self.f, self.nu, self.y_max = f, nu, y_max
        c = curves(rows, "K")
        groups = c.keys.groupby(["kappa", "W"], sort=True).ngroup().to_numpy()
        self.curves = Curves(c.keys.assign(group=groups), c.excess, c.values)
        self.own_f = np.full(len(c.keys), np.nan)
        if per_curve_f is not None and not per_curve_f.empty:
            own = per_curve_f.set_index(["W", "seed", "direction"])["f_size"]
            idx = pd.MultiIndex.from_frame(c.keys[["W", "seed", "direction"]])
            self.own_f = own.reindex(idx).to_numpy(dtype=float)
        self.results = Results()

    def _base_mask(self, c: Curves) -> np.ndarray:
        x = np.abs(c.excess)[None, :] * c.keys["W"].to_numpy(float)[:, None] ** (1 / self.nu)
        return (c.excess < 0)[None, :] & (x >= 1.0) & (np.abs(c.excess) <= 1.0)[None, :]

    def slopes(self, positions: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """Slope of log K against log |Dgamma| of every curve below gamma_c in the window, and
        the phi = f - <slope> the window converged with."""
        c = self.curves if positions is None else self.curves.take(positions)
        base = self._base_mask(c)
        log_x = np.log(np.abs(c.excess))
        slope = row_slopes(log_x, c.values, base)
        kappa = c.keys["kappa"].to_numpy(float)[:, None]
        phi = self.f.value - nanmean(slope)
        for _ in range(20):
            if not np.isfinite(phi):
                break
            bend = kappa / np.abs(c.excess)[None, :] ** phi < self.y_max
            slope = row_slopes(log_x, c.values, base & bend)
            new = self.f.value - nanmean(slope)
            if abs(new - phi) < 1e-6:
                break
            phi = new
        return slope, float(self.f.value - nanmean(slope))

    def _widom(self, positions: np.ndarray | None = None) -> tuple[float, float]:
        c = self.curves if positions is None else self.curves.take(positions)
        keep = self._base_mask(c).any(axis=0)
        logged = []
        for g, m in ensemble_mean(c, by="group").items():
            kappa = c.keys.loc[c.keys["group"] == g, "kappa"].iloc[0]
            W = c.keys.loc[c.keys["group"] == g, "W"].iloc[0]
            inside = keep & (np.abs(c.excess) * W ** (1 / self.nu) >= 1.0)
            lx, ly, dly = log_curve(np.abs(c.excess[inside]), m.mean[inside], m.sem[inside])
            logged.append((np.log(kappa), lx, ly, dly))
        if len(logged) < 2:
            return float("nan"), float("nan")

        def objective(p):
            return houdayer_hartmann([scaled(lk - p[0] * lx, ly - self.f.value * lx, dly)
                                      for lk, lx, ly, dly in logged])

        best, quality = fit_collapse(objective, [[g] for g in PHI_GRID], [PHI_BOUNDS])
        return float(best[0]), quality

    def _statistic(self, positions: np.ndarray) -> np.ndarray:
        slope, _ = self.slopes(positions)
        own = self.own_f[positions] - slope
        return np.array([-nanmean(slope), nanmean(own), self._widom(positions)[0]])

    def run(self, n_resamples: int = N_RESAMPLES, seed: int = SEED) -> "BendingScaling":
        """Fit phi three ways and bootstrap the fits over seeds."""
        slope, _ = self.slopes()
        self.results.per_curve = self.curves.keys.assign(slope=slope,
                                                         phi=self.f.value - slope,
                                                         phi_own_f=self.own_f - slope)
        self.results.curves = self.curves
        phi_w, self.results.S_widom = self._widom()
        est = bootstrap_units(seed_units(self.curves.keys), self._statistic,
                              n_resamples=n_resamples, seed=seed)
        f_err = self.f.error if np.isfinite(self.f.error) else 0.0
        neg_slope, own, widom = est
        self.results.phi = Estimate(self.f.value + neg_slope.value,
                                    float(np.hypot(neg_slope.error, f_err)))
        self.results.phi_own_f = own
        self.results.phi_minus_f = neg_slope
        self.results.phi_collapse = Estimate(phi_w, float(np.hypot(widom.error, f_err)))
        return self
