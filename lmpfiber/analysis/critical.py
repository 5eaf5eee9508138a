"""Statistics of the critical point of each sample versus W and z.

Per curve (a sample sheared one way): |gamma_c|, the modulus discontinuity K_c = K(gamma_c)
(paper Fig. 2), K_c / rho with rho the length density (Fig. 7b), the critical participation
ratio psi_c (Figs. 3b, A6) and psi_c N_b, the number of bonds of the tensional backbone
(Fig. A8). Fitted trends, each with a bootstrap error over seeds:

* V(gamma_c) ~ W^-b (Fig. 5a inset; the paper finds b = 2);
* <K_c / rho> = c0 + c1 / W, extrapolated to 1/W -> 0 (Fig. 7b, "of order 0.01");
* <psi_c N_b> ~ W^(d_f), the backbone's fractal dimension (Fig. A8; the paper finds 2).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from MDAnalysis.analysis.results import Results

from .bootstrap import N_RESAMPLES, SEED, bootstrap_units, seed_units
from .ensemble import relative_variance
from .powerlaw import fit_power_law

#: Per-curve quantities summarized by W (column of :func:`lmpfiber.analysis.table.samples`).
QUANTITIES = ("abs_gamma_c", "K_c", "Kc_over_rho", "psi_c", "psi_c_Nb")


def _with_backbone(samples: pd.DataFrame) -> pd.DataFrame:
    if "psi_c" in samples and "n_bonds" in samples:
        return samples.assign(psi_c_Nb=samples["psi_c"] * samples["n_bonds"])
    return samples


def summarize_by(samples: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """Mean, standard error, variance and R_V of each quantity per group of ``keys``.

    Columns ``<q>_mean``, ``<q>_sem``, ``<q>_var``, ``<q>_RV`` for the quantities present, and
    ``n`` (curves) and ``n_seeds``.
    """
    samples = _with_backbone(samples)
    present = [q for q in QUANTITIES if q in samples and samples[q].notna().any()]
    rows = []
    for key, part in samples.groupby(keys, sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(keys, key), n=len(part), n_seeds=part["seed"].nunique())
        for q in present:
            v = part[q].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            row[f"{q}_mean"] = float(np.mean(v)) if v.size else float("nan")
            row[f"{q}_sem"] = float(np.std(v, ddof=1) / np.sqrt(v.size)) if v.size > 1 \
                else float("nan")
            row[f"{q}_var"] = float(np.var(v)) if v.size > 1 else float("nan")
            row[f"{q}_RV"] = relative_variance(v)
        rows.append(row)
    return pd.DataFrame(rows)


def extrapolate_inverse_size(W: np.ndarray, y: np.ndarray) -> float:
    """Intercept c0 of y = c0 + c1 / W by least squares (NaN with fewer than two sizes)."""
    W = np.asarray(W, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(y) & (W > 0)
    if np.unique(W[ok]).size < 2:
        return float("nan")
    return float(np.polyfit(1.0 / W[ok], y[ok], 1)[1])


class CriticalStatistics:
    """Critical-point statistics of an ensemble, by W, with bootstrap errors of the trends.

    Parameters
    ----------
    samples : pandas.DataFrame
        One row per curve (:func:`lmpfiber.analysis.table.samples`) of one system.

    After :meth:`run`, ``results`` holds ``by_W`` (:func:`summarize_by` over W) and the
    Estimates ``var_gamma_c_exponent`` (b), ``Kc_over_rho_inf``, ``Kc_inf`` and
    ``backbone_dimension`` (NaN where the data do not allow them).
    """

    TRENDS = ("var_gamma_c_exponent", "Kc_over_rho_inf", "Kc_inf", "backbone_dimension")

    def __init__(self, samples: pd.DataFrame):
        self.samples = _with_backbone(samples.reset_index(drop=True))
        self.results = Results()

    def _trends(self, positions: np.ndarray) -> np.ndarray:
        t = summarize_by(self.samples.iloc[positions], ["W"])

        def col(name):
            return t[name].to_numpy() if name in t else np.full(len(t), np.nan)

        return np.array([
            -fit_power_law(t["W"], col("abs_gamma_c_var"), min_points=2)[0],
            extrapolate_inverse_size(t["W"], col("Kc_over_rho_mean")),
            extrapolate_inverse_size(t["W"], col("K_c_mean")),
            fit_power_law(t["W"], col("psi_c_Nb_mean"), min_points=2)[0],
        ])

    def run(self, n_resamples: int = N_RESAMPLES, seed: int = SEED) -> "CriticalStatistics":
        """Summaries by W and the bootstrap errors of the trends."""
        self.results.by_W = summarize_by(self.samples, ["W"])
        est = bootstrap_units(seed_units(self.samples), self._trends,
                              n_resamples=n_resamples, seed=seed)
        for name, e in zip(self.TRENDS, est):
            self.results[name] = e
        return self


def by_connectivity(samples: pd.DataFrame, digits: int = 3) -> pd.DataFrame:
    """:func:`summarize_by` over (z, W), z rounded to ``digits`` (paper Figs. 6 and A3);
    empty unless the samples span two connectivities or more."""
    if "z" not in samples or samples["z"].round(digits).nunique() < 2:
        return pd.DataFrame()
    return summarize_by(samples.assign(z=samples["z"].round(digits)), ["z", "W"])

