"""Finite-size scaling of central-force sweeps: nu, f, lambda and the force-moment exponents.

Scaling forms (paper Sec. III; equations numbered as the paper's LaTeX numbers them), with
x = Dgamma W^(1/nu):

* stiffness (Eq. 10, Fig. 9): K - K_c = W^(-f/nu) F(x), F ~ x^f in the critical regime x > 1;
* differential nonaffinity (Eq. 9, Fig. 4; dGamma defined by Eq. 8, which the appendix calls
  Eq. 7): dGamma = W^(lambda/nu) H(x), H ~ x^-lambda for x > 1, constant below; its ensemble
  mean is coarse-grained by pairs of points first (Fig. A5b).

:class:`FiniteSizeScaling` fits both collapses at once, with one shared nu, by minimizing the
mean Houdayer-Hartmann quality (:mod:`.collapse`) over (1/nu, -f/nu, lambda/nu). With one
collapse it fits that one; with neither (one size only) nu follows self-consistently from
hyperscaling, nu = (f + 2)/d (as the paper does in 3D, Fig. A10). Then, in the size-dependent
window 1 < x < 30 (Figs. 8, A9): f of every curve (power law of K - K_c with its own K_c and
gamma_c), ``f`` their mean, ``f_ensemble`` the exponent of the ensemble means, and the force
moment exponents q_k of M_k ~ Dgamma^(q_k) (Fig. A4); in the fixed window 0.055-1.0 (Fig. A9)
the per-size mean f for comparison. Every number comes with a bootstrap error over seeds, the
collapse refitted in every resample.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from MDAnalysis.analysis.results import Results

from .bootstrap import N_RESAMPLES, SEED, bootstrap_units, seed_units
from .collapse import Scaled, fit_collapse, houdayer_hartmann, log_curve, product_grid, scaled
from .ensemble import coarse_grain, ensemble_mean
from .powerlaw import (SIZE_WINDOW, fixed_window, nanmean, pooled_exponent, row_slopes,
                       size_window)
from .table import Curves, curves

#: |Dgamma| range of the collapses (above the first decade of the sweep, where K - K_c is
#: the difference of two nearly equal moduli).
COLLAPSE_RANGE = (1e-5, 1.0)
#: Bounds and start grid of 1/nu, -f/nu (K) and lambda/nu (dGamma).
BOUNDS = {"a": (0.05, 3.0), "K": (-5.0, 5.0), "dGamma": (-5.0, 10.0)}
GRID = {"a": np.linspace(0.3, 1.5, 7), "K": np.linspace(-1.5, 0.0, 6),
        "dGamma": np.linspace(0.0, 3.0, 6)}
#: Force moments of Fig. A4.
MOMENTS = ("M1", "M2", "M3")


class FiniteSizeScaling:
    """Collapses and exponents of an ensemble of central-force sweeps of one system.

    Parameters
    ----------
    sweep : pandas.DataFrame
        Central-force sweep states (:func:`lmpfiber.analysis.table.sweeps`) of one system.
    dim : int
        Dimension d (hyperscaling f = d nu - 2).
    collapse_range : (float, float)
        |Dgamma| range of the collapses.
    coarse : int
        Bins averaged together in the ensemble mean of dGamma before its collapse (Fig. A5b).
    nu : float or None
        Fix nu instead of fitting it.

    After :meth:`run`, ``results`` holds Estimates (``nu``, ``f``, ``f_ensemble``,
    ``f_collapse``, ``lambda``, ``q1``.., ``hyperscaling_f`` = f - (d nu - 2), ``f_W<W>``,
    ``f_fixed_W<W>``, ``nu_hyperscaling`` and ``f_hyperscaling``: nu and f self-consistent
    with hyperscaling, as the paper takes them, whatever nu the rest uses), ``nu_source``
    ("collapse", "hyperscaling" or "fixed"), ``collapse_quality`` (S of each collapse at the
    optimum), ``per_curve`` (f of every curve in both windows), ``means`` (the collapse data
    by W: Dgamma, mean, sem) and ``ensemble`` (column -> (Dgamma, {W: Mean}) of ``dK`` =
    K - K_c, ``dGamma``, ``M1``..``M3``), which the figures draw.
    """

    def __init__(self, sweep: pd.DataFrame, dim: int, *,
                 collapse_range: tuple[float, float] = COLLAPSE_RANGE, coarse: int = 2,
                 nu: float | None = None):
        self.dim, self.range, self.coarse, self.nu_fixed = int(dim), collapse_range, coarse, nu
        frame = sweep
        if "K" in sweep and "K_c" in sweep:
            frame = sweep.assign(dK=sweep["K"] - sweep["K_c"])
        self.curves: dict[str, Curves] = {}
        for col in ("dK", "dGamma") + MOMENTS:
            if col in frame and frame[col].notna().any():
                self.curves[col] = curves(frame, col)
        self.keys = next(iter(self.curves.values())).keys if self.curves else None
        self.sets = [s for s in ("K", "dGamma") if self._collapsible(s)]
        self.results = Results()

    def _collapsible(self, name: str) -> bool:
        col = "dK" if name == "K" else name
        return col in self.curves and self.curves[col].keys["W"].nunique() >= 2

    def _means(self, name: str, positions=None) -> dict[int, tuple[np.ndarray, ...]]:
        """Per W: (Dgamma, mean, sem) of the collapse data set ``name`` in the range."""
        c = self.curves["dK" if name == "K" else name]
        out = {}
        for W, m in ensemble_mean(c, positions).items():
            x = c.excess
            if name == "dGamma":
                x, m = coarse_grain(c.excess, m, self.coarse)
            inside = (x >= self.range[0]) & (x <= self.range[1])
            out[int(W)] = (x[inside], m.mean[inside], m.sem[inside])
        return out

    def _logged(self, positions=None) -> dict[str, dict[int, tuple[np.ndarray, ...]]]:
        return {s: {W: log_curve(*v) for W, v in self._means(s, positions).items()}
                for s in self.sets}

    @staticmethod
    def _scaled(logged: dict[int, tuple], a: float, omega: float) -> list[Scaled]:
        return [scaled(lx + a * np.log(W), ly - omega * np.log(W), dly)
                for W, (lx, ly, dly) in logged.items() if lx.size]

    def _quality(self, theta: np.ndarray, logged) -> list[float]:
        return [houdayer_hartmann(self._scaled(logged[s], theta[0], theta[1 + i]))
                for i, s in enumerate(self.sets)]

    def _collapse(self, positions=None, start=None) -> tuple[np.ndarray, list[float]]:
        """Best (1/nu, omega of each set) and the quality of each set; from ``start`` (a
        previous best) instead of the start grid when given."""
        logged = self._logged(positions)
        fixed = self.nu_fixed is not None
        names = ([] if fixed else ["a"]) + self.sets

        def theta(t):
            return np.r_[1 / self.nu_fixed, t] if fixed else np.asarray(t, dtype=float)

        def objective(t):
            return float(np.mean(self._quality(theta(t), logged)))

        grid = (product_grid(*[GRID[n] for n in names]) if start is None
                else [start[1:] if fixed else start])
        best, _ = fit_collapse(objective, grid, [BOUNDS[n] for n in names])
        return theta(best), self._quality(theta(best), logged)

    def per_curve_f(self, nu: float, positions=None) -> pd.DataFrame:
        """f of every curve: power law of K - K_c in the size-dependent and the fixed window."""
        c = self.curves["dK"] if positions is None else self.curves["dK"].take(positions)
        log_x = np.log(c.excess)
        return c.keys.assign(
            f_size=row_slopes(log_x, c.values, size_window(c.excess, c.keys["W"], nu)),
            f_fixed=row_slopes(log_x, c.values, fixed_window(c.excess)[None, :]))

    def _hyperscaling_nu(self, positions=None) -> float:
        """nu = (f + 2)/d with f the mean per-curve f in the window set by that nu, iterated
        from f = 0.8 to a fixed point."""
        nu = (0.8 + 2.0) / self.dim
        for _ in range(50):
            f = nanmean(self.per_curve_f(nu, positions)["f_size"])
            new = (f + 2.0) / self.dim if np.isfinite(f) and f > -2 else float("nan")
            if not np.isfinite(new) or abs(new - nu) < 1e-6:
                return new
            nu = new
        return nu

    def _estimates(self, positions=None, start=None) -> dict[str, float]:
        out: dict[str, float] = {}
        paper = self._hyperscaling_nu(positions) if "dK" in self.curves else None
        if self.sets:
            theta, quality = self._collapse(positions, start)
            out["nu"] = 1.0 / theta[0]
            for i, s in enumerate(self.sets):
                out["f_collapse" if s == "K" else "lambda"] = (
                    -theta[1 + i] if s == "K" else theta[1 + i]) / theta[0]
                out[f"S_{s}"] = quality[i]
        elif self.nu_fixed is not None:
            out["nu"] = float(self.nu_fixed)
        elif paper is not None:
            out["nu"] = paper
        else:
            return out
        out.update(self._window_exponents(out["nu"], positions))
        if paper is not None:  # the paper's nu, beside whichever the rest uses
            out["nu_hyperscaling"] = paper
            out["f_hyperscaling"] = (nanmean(self.per_curve_f(paper, positions)["f_size"])
                                     if np.isfinite(paper) else float("nan"))
        return out

    def _window_exponents(self, nu: float, positions=None) -> dict[str, float]:
        out: dict[str, float] = {}
        if not np.isfinite(nu):
            return out
        if "dK" in self.curves:
            per = self.per_curve_f(nu, positions)
            out["f"] = nanmean(per["f_size"])
            out["hyperscaling_f"] = out["f"] - (self.dim * nu - 2.0)
            means = {W: m.mean for W, m in ensemble_mean(self.curves["dK"], positions).items()}
            out["f_ensemble"] = pooled_exponent(self.curves["dK"].excess, means, nu)
            for W, part in per.groupby("W"):
                out[f"f_W{W}"] = nanmean(part["f_size"])
                out[f"f_fixed_W{W}"] = nanmean(part["f_fixed"])
        for k, col in enumerate(MOMENTS, start=1):
            if col in self.curves:
                c = self.curves[col]
                means = {W: m.mean for W, m in ensemble_mean(c, positions).items()}
                out[f"q{k}"] = pooled_exponent(c.excess, means, nu, SIZE_WINDOW)
        return out

    def run(self, n_resamples: int = N_RESAMPLES, seed: int = SEED) -> "FiniteSizeScaling":
        """Fit everything on all samples, then bootstrap it over seeds."""
        r = self.results
        r.estimates, r.collapse_quality, r.nu_source = {}, {}, "none"
        r.per_curve, r.means, r.ensemble = pd.DataFrame(), {}, {}
        if self.keys is None:
            return self
        point = self._estimates()
        if not point:
            return self
        r.nu_source = ("fixed" if self.nu_fixed is not None else
                       "collapse" if self.sets else "hyperscaling")
        start = None
        if self.sets:
            nu = point["nu"]
            start = np.r_[1 / nu, [(-point["f_collapse"] if s == "K" else point["lambda"]) / nu
                                   for s in self.sets]]
        names = list(point)

        def statistic(positions):
            est = self._estimates(positions, start)
            return np.array([est.get(n, np.nan) for n in names])

        est = bootstrap_units(seed_units(self.keys), statistic, n_resamples=n_resamples,
                              seed=seed)
        r.estimates = {n: e for n, e in zip(names, est) if not n.startswith("S_")}
        r.collapse_quality = {n[2:]: point[n] for n in names if n.startswith("S_")}
        r.per_curve = self.per_curve_f(point["nu"]) if "dK" in self.curves else pd.DataFrame()
        r.means = {s: self._means(s) for s in ("K", "dGamma")
                   if ("dK" if s == "K" else s) in self.curves}
        r.ensemble = {col: (c.excess, ensemble_mean(c)) for col, c in self.curves.items()}
        return self
