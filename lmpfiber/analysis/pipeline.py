"""Every analysis the table allows, in order, with a note for each one it does not.

:func:`analyze` picks the system with the most curves (model, d, z) and runs on it: the
critical-point statistics (:mod:`.critical`), the finite-size scaling (:mod:`.scaling`), the
self-averaging (:mod:`.ensemble`) with the nu found, and phi (:mod:`.bending`) with that f and
nu; K_c/rho versus 1/W for every model; gamma_c, K_c, psi_c versus z over the connectivities
of the system's model and dimension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from MDAnalysis.analysis.results import Results

from ..errors import ParameterError, check_integer, check_range
from .bending import BendingScaling
from .bootstrap import N_RESAMPLES, SEED, Estimate
from .critical import CriticalStatistics, by_connectivity
from .ensemble import OFF_CRITICAL, SelfAveraging, ensemble_mean
from .scaling import BOUNDS, COLLAPSE_RANGE, FiniteSizeScaling
from .table import SYSTEM_KEYS, curves, missing, samples, sweeps

#: Figure file formats.
FORMATS = ("png", "pdf")


@dataclass(frozen=True)
class Options:
    """Analysis settings: bootstrap resamples and seed, a fixed nu (None: fit it), the
    |Dgamma| range of the collapses, the dGamma coarse-graining width (bins), the |Dgamma| of
    the off-critical relative variance, and the figure file formats."""

    n_bootstrap: int = N_RESAMPLES
    seed: int = SEED
    nu: float | None = None
    collapse_range: tuple[float, float] = COLLAPSE_RANGE
    coarse: int = 2
    off_critical: float = OFF_CRITICAL
    formats: tuple[str, ...] = ("png", "pdf")

    def __post_init__(self):
        check_integer("n_bootstrap", self.n_bootstrap, 2)
        check_integer("seed", self.seed, 0)
        if self.nu is not None:
            check_range("nu", self.nu, 0.0, lo_open=True)
        lo, hi = self.collapse_range
        check_range("collapse_range", lo, 0.0, lo_open=True)
        check_range("collapse_range", hi, lo, lo_open=True)
        check_integer("coarse", self.coarse, 1)
        check_range("off_critical", self.off_critical, 0.0, lo_open=True)
        bad = [f for f in self.formats if f not in FORMATS]
        if bad or not self.formats:
            raise ParameterError("formats", f"choose one or more of {', '.join(FORMATS)}, got "
                                            f"{', '.join(self.formats) or 'none'}")


def _system_keys(frame: pd.DataFrame) -> pd.DataFrame:
    """The system keys of each row, z rounded to 3 decimals."""
    return frame[list(SYSTEM_KEYS)].assign(z=frame["z"].round(3))


def main_system(table: pd.DataFrame) -> tuple[dict, pd.Series, list[dict]]:
    """The system with the most curves: its keys, the row mask of its states, and every
    system of the table (keys and number of curves)."""
    keys = _system_keys(table)
    per = samples(table)
    per_keys = _system_keys(per)
    counts = per_keys.groupby(["model", "dim", "z"], dropna=False).size().reset_index(name="n")
    counts = counts.sort_values(["n", "model", "dim", "z"], ascending=[False, True, True, True])
    best = counts.iloc[0]
    system = {"model": str(best["model"]), "dim": int(best["dim"]),
              "z": None if pd.isna(best["z"]) else float(best["z"])}
    z_ok = keys["z"].isna() if system["z"] is None else keys["z"] == system["z"]
    mask = (keys["model"] == system["model"]) & (keys["dim"] == system["dim"]) & z_ok
    systems = [{"model": str(r.model), "dim": int(r.dim),
                "z": None if pd.isna(r.z) else float(r.z), "curves": int(r.n)}
               for r in counts.itertuples()]
    return system, mask, systems


def _models(table: pd.DataFrame, system: dict, main: Results, opt: Options) -> dict:
    """Per (model, z) of the system's dimension: the K_c summary by W and the 1/W -> 0
    extrapolation of <K_c/rho> (paper Fig. 7b); ``main`` holds those of the system."""
    out: dict = {}
    central = table[(table["kappa"] == 0) & (_system_keys(table)["dim"] == system["dim"])]
    if "K_c" not in central or not central["K_c"].notna().any():
        return out
    per = samples(central)
    keys = _system_keys(per)
    for (model, z), part in per.groupby([keys["model"], keys["z"]], dropna=False):
        same_z = pd.isna(z) if system["z"] is None else z == system["z"]
        crit = main if model == system["model"] and same_z else \
            CriticalStatistics(part).run(opt.n_bootstrap, opt.seed).results
        key = "Kc_over_rho_inf" if "Kc_over_rho" in part else "Kc_inf"
        out[str(model) if pd.isna(z) else f"{model}, z = {z:g}"] = (crit.by_W, crit[key])
    return out


def analyze(table: pd.DataFrame, opt: Options | None = None) -> Results:
    """Run every analysis the (loaded) table allows.

    Returns
    -------
    MDAnalysis.analysis.results.Results
        ``system``, ``systems``, ``samples``, ``critical``, ``models``, ``by_z``, ``fss``,
        ``self_averaging``, ``bending``, ``sweep_means`` (None where not possible) and
        ``notes`` (what was skipped and why).
    """
    opt = opt or Options()
    a = Results(notes=[], fss=None, self_averaging=None, bending=None,
                sweep_means={})
    a.system, mask, a.systems = main_system(table)
    if len(a.systems) > 1:
        a.notes.append(f"the table holds {len(a.systems)} systems; the exponents are those of "
                       f"the one with the most curves ({a.system}); Fig. 7b shows every model")
    own = table[mask]
    central = own[own["kappa"] == 0]
    if central.empty:
        central = own[own["kappa"] == own["kappa"].min()]
        a.notes.append("no central-force samples: critical strains from the bend-stabilized "
                       f"ones with the smallest kappa ({central['kappa'].iloc[0]:g})")
    a.samples = samples(central)
    a.critical = CriticalStatistics(a.samples).run(opt.n_bootstrap, opt.seed).results
    if a.samples["W"].nunique() < 2:
        a.notes.append("one system size only: no collapse and no trend in W (V(gamma_c), "
                       "K_c/rho at 1/W -> 0, backbone dimension, R_V exponents); nu, if "
                       "sweeps allow, from hyperscaling nu = (f + 2)/d self-consistently")
    a.models = _models(table, a.system, a.critical, opt)
    same = table[_system_keys(table)["model"].eq(a.system["model"])
                 & _system_keys(table)["dim"].eq(a.system["dim"]) & (table["kappa"] == 0)]
    a.by_z = by_connectivity(samples(same)) if not same.empty else pd.DataFrame()
    _scaling(a, sweeps(central), opt)
    _bending(a, sweeps(own, bending=True), opt)
    return a


def _scaling(a: Results, sweep: pd.DataFrame, opt: Options) -> None:
    if sweep.empty:
        a.notes.append("no central-force sweep states (phase 'sweep', excess > 0): Figs. 2, 3, "
                       "4, 5, 8, 9, A4, A5, A9 and the exponents f, nu, lambda, q_k skipped")
        return
    for col in ("energy", "sigma", "K", "psi"):
        if col in sweep and sweep[col].notna().any():
            frame = sweep.assign(sigma=sweep["sigma"] * sweep["direction"]) \
                if col == "sigma" else sweep
            c = curves(frame, col)
            a.sweep_means[col] = (c.excess, ensemble_mean(c))
    absent = missing(sweep, ["K", "K_c", "dGamma", "M1", "M2", "M3", "psi"])
    if absent:
        a.notes.append(f"columns without data: {', '.join(absent)} (the figures and fits that "
                       "need them are skipped)")
    fss = FiniteSizeScaling(sweep, a.system["dim"], collapse_range=opt.collapse_range,
                            coarse=opt.coarse, nu=opt.nu)
    a.fss = fss.run(opt.n_bootstrap, opt.seed).results
    nu = a.fss.estimates.get("nu", Estimate(np.nan, np.nan)).value
    lo, hi = BOUNDS["a"]
    if a.fss.nu_source == "collapse" and np.isfinite(nu) and not lo * 1.001 < 1 / nu < hi / 1.001:
        a.notes.append(f"the collapse did not determine nu: its 1/nu = {1 / nu:.3g} lies on the "
                       f"bound of the search ({lo:g}, {hi:g}); more sizes or samples are needed, "
                       "or fix nu (--nu, e.g. from hyperscaling)")
    if np.isfinite(nu):
        a.self_averaging = SelfAveraging(sweep, nu, opt.off_critical).run(
            opt.n_bootstrap, opt.seed).results


def _bending(a: Results, rows: pd.DataFrame, opt: Options) -> None:
    if rows.empty or "K" not in rows:
        a.notes.append("no bend-stabilized samples (kappa > 0, phases below/above): phi and "
                       "Fig. A13 skipped")
        return
    est = a.fss.estimates if a.fss is not None else {}
    f, nu = est.get("f"), est.get("nu")
    if f is None or nu is None or not np.isfinite(f.value):
        a.notes.append("bend-stabilized samples present but no central-force f and nu: phi "
                       "skipped (it needs both, paper Sec. III)")
        return
    a.bending = BendingScaling(rows, f, nu.value, a.fss.get("per_curve")).run(
        opt.n_bootstrap, opt.seed).results
