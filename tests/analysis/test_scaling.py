"""Finite-size scaling: exponents recovered from synthetic ensembles with known values."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import central_ensemble

from lmpfiber.analysis.scaling import FiniteSizeScaling
from lmpfiber.analysis.table import load_table, sweeps

TRUE = {"nu": 1.4, "f": 0.8, "f_ensemble": 0.8, "f_collapse": 0.8, "lambda": 1.8,
        "q1": 1.3, "q2": 2.5, "q3": 3.7, "hyperscaling_f": 0.0, "nu_hyperscaling": 1.4,
        "f_hyperscaling": 0.8}


def _fss(n_seeds, seed=0, Ws=(16, 32, 64), n_resamples=30, **kw):
    table = load_table(central_ensemble(Ws, n_seeds, seed=seed, noise=0.05))
    return FiniteSizeScaling(sweeps(table), 2, **kw).run(n_resamples=n_resamples,
                                                         seed=1).results


@pytest.fixture(scope="module")
def small():
    return _fss(6, seed=11)


@pytest.fixture(scope="module")
def large():
    return _fss(24, seed=12)


def test_exponents_are_recovered_within_their_bootstrap_errors(large):
    est = large.estimates
    assert large.nu_source == "collapse"
    for key, true in TRUE.items():
        e = est[key]
        assert 0 < e.error < 0.1, key
        assert abs(e.value - true) < 3 * e.error, (key, e.value, e.error)
    assert est["nu"].value == pytest.approx(1.4, abs=0.03)
    assert est["f"].value == pytest.approx(0.8, abs=0.01)
    assert est["lambda"].value == pytest.approx(1.8, abs=0.1)
    assert large.collapse_quality["K"] < 3 and large.collapse_quality["dGamma"] < 5
    # the paper's way beside the collapse: nu = (f + 2)/d with the f of nu's own window
    assert est["nu_hyperscaling"].value == pytest.approx(
        (est["f_hyperscaling"].value + 2) / 2, abs=1e-5)


def test_errors_shrink_with_more_samples(small, large):
    for key in ("nu", "f", "f_collapse", "lambda"):
        assert large.estimates[key].error < 0.75 * small.estimates[key].error, key


def test_fixed_window_shows_the_finite_size_trend_of_fig_A9(large):
    est = large.estimates
    for W in (16, 32, 64):
        assert est[f"f_W{W}"].value == pytest.approx(0.8, abs=0.01)
    assert est["f_fixed_W16"].value > est["f_fixed_W32"].value > est["f_fixed_W64"].value
    assert est["f_fixed_W16"].value > 0.83  # the window 0.055-1 reaches x < 1 at W = 16
    per = large.per_curve
    assert len(per) == 3 * 24 * 2 and per["f_size"].notna().all()


def test_one_size_takes_nu_from_hyperscaling():
    r = _fss(4, seed=3, Ws=(32,))
    nu, f = r.estimates["nu"].value, r.estimates["f"].value
    assert r.nu_source == "hyperscaling"
    assert nu == pytest.approx((f + 2) / 2, abs=1e-5)
    assert f == pytest.approx(0.8, abs=0.02)
    assert "lambda" not in r.estimates and r.collapse_quality == {}
    assert (r.estimates["nu_hyperscaling"].value, r.estimates["f_hyperscaling"].value) == (nu, f)


def test_a_fixed_nu_is_kept():
    r = _fss(4, seed=5, nu=1.5, n_resamples=8)
    assert r.nu_source == "fixed"
    assert r.estimates["nu"].value == 1.5 and r.estimates["nu"].error == 0
    assert r.estimates["f_collapse"].value == pytest.approx(0.8, abs=0.15)


def test_the_ensemble_means_are_kept_for_the_figures(large):
    excess, means = large.ensemble["dK"]
    assert set(means) == {16, 32, 64}
    assert excess.size == 49 and excess[0] == pytest.approx(1e-6)
    assert np.all(means[64].n[1:] == 48)
    x, mean, sem = large.means["dGamma"][16]
    assert x.size == 20  # 49 bins in pairs, 1e-5 <= Dgamma <= 1
    assert np.all(sem > 0)
