"""Ensemble means at equal excess strain and the self-averaging ratios of paper Fig. 5."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from synthetic import GRID

from lmpfiber.analysis.ensemble import (Mean, SelfAveraging, coarse_grain, ensemble_mean,
                                        relative_variance)
from lmpfiber.analysis.table import curves, load_table, sweeps


def _self_averaging_table(a_c=0.6, a_off=2.0, n_seeds=40, seed=0):
    """E, sigma, K with relative spread 0.3 W^(-a/2): a_c up to Dgamma = 0.5, a_off above."""
    rng = np.random.default_rng(seed)
    frames = []
    for W in (16, 32, 64, 128):
        sd = np.where(GRID < 0.5, 0.3 * W ** (-a_c / 2), 0.3 * W ** (-a_off / 2))
        for s in range(n_seeds):
            for d in (1, -1):
                cols = {c: GRID * (1 + sd * rng.standard_normal()) for c in ("energy", "K")}
                cols["sigma"] = d * GRID * (1 + sd * rng.standard_normal())
                frames.append(pd.DataFrame({"W": W, "seed": s, "direction": d, "gamma_c": 0.3,
                                            "phase": "sweep", "excess": GRID, **cols}))
    return load_table(pd.concat(frames, ignore_index=True))


def test_relative_variance_exponents_are_recovered():
    table = _self_averaging_table()
    r = SelfAveraging(sweeps(table), nu=1.4).run(n_resamples=40, seed=1).results
    for obs in ("energy", "sigma", "K"):
        for tag, true in (("critical", 0.6), ("off", 2.0)):
            e = r.exponents[f"{obs}_{tag}"]
            assert 0 < e.error < 0.3 and abs(e.value - true) < 3 * e.error, (obs, tag, e)
    row = r.by_W[(r.by_W["W"] == 64) & (r.by_W["observable"] == "K")].iloc[0]
    assert row["excess_c"] == pytest.approx(64 ** (-1 / 1.4), rel=0.16)  # nearest bin
    rows = table[(table["W"] == 64) & np.isclose(table["excess"], 1.0)]
    assert row["RV_off"] == pytest.approx(rows["K"].var(ddof=0) / rows["K"].mean() ** 2)


def test_ensemble_mean_and_coarse_graining():
    rows = _self_averaging_table(n_seeds=3)
    c = curves(sweeps(rows), "K")
    m = ensemble_mean(c)[32]
    vals = c.values[c.keys["W"].to_numpy() == 32]
    assert m.mean == pytest.approx(vals.mean(axis=0))
    assert m.sem == pytest.approx(vals.std(axis=0, ddof=1) / np.sqrt(6))
    assert np.all(m.n == 6)
    x, cg = coarse_grain(c.excess, m, 2)
    assert x.size == 24 and x[0] == pytest.approx(np.sqrt(c.excess[0] * c.excess[1]))
    assert cg.mean[0] == pytest.approx(m.mean[:2].mean())
    assert cg.sem[0] == pytest.approx(np.hypot(*m.sem[:2]) / 2)
    assert coarse_grain(c.excess, m, 1)[1] is m
    assert isinstance(cg, Mean)


def test_relative_variance():
    assert relative_variance(np.array([1.0, 3.0])) == pytest.approx(1.0 / 4.0)
    assert np.isnan(relative_variance(np.array([1.0, np.nan])))
