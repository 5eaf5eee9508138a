"""Critical-point statistics by W and z: trends with bootstrap errors."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from synthetic import central_ensemble

from lmpfiber.analysis.critical import (CriticalStatistics, by_connectivity,
                                        extrapolate_inverse_size, summarize_by)
from lmpfiber.analysis.table import load_table, samples


@pytest.fixture(scope="module")
def per_curve():
    return samples(load_table(central_ensemble((16, 32, 64, 128), 30, seed=8)))


def test_trends_are_recovered_within_their_bootstrap_errors(per_curve):
    r = CriticalStatistics(per_curve).run(n_resamples=60, seed=3).results
    for key, true in (("var_gamma_c_exponent", 2.0), ("Kc_over_rho_inf", 0.01),
                      ("backbone_dimension", 2.0)):
        e = r[key]
        assert 0 < e.error and abs(e.value - true) < 3 * e.error, (key, e)
    assert r.Kc_over_rho_inf.error < 0.003
    assert r.Kc_inf.value == pytest.approx(1.7 * r.Kc_over_rho_inf.value, rel=1e-9)


def test_summaries_by_size_are_the_plain_statistics(per_curve):
    t = summarize_by(per_curve, ["W"])
    part = per_curve[per_curve["W"] == 32]["abs_gamma_c"].to_numpy()
    row = t[t["W"] == 32].iloc[0]
    assert row["n"] == 60 and row["n_seeds"] == 30
    assert row["abs_gamma_c_mean"] == pytest.approx(part.mean())
    assert row["abs_gamma_c_sem"] == pytest.approx(part.std(ddof=1) / np.sqrt(60))
    assert row["abs_gamma_c_var"] == pytest.approx(part.var())
    assert row["abs_gamma_c_RV"] == pytest.approx(part.var() / part.mean() ** 2)


def test_extrapolation_in_inverse_size():
    W = np.array([10, 20, 40])
    assert extrapolate_inverse_size(W, 0.01 + 0.3 / W) == pytest.approx(0.01)
    assert np.isnan(extrapolate_inverse_size(W[:1], np.array([0.1])))


def test_connectivity_table_needs_two_connectivities():
    a = samples(load_table(central_ensemble((16,), 3, z=3.3, seed=1)))
    b = samples(load_table(central_ensemble((16,), 3, z=3.6, seed=2)))
    assert by_connectivity(a).empty
    t = by_connectivity(pd.concat([a, b]))
    assert t["z"].tolist() == [3.3, 3.6] and t["n"].tolist() == [6, 6]
    assert "K_c_mean" in t and "psi_c_mean" in t
