"""Power-law fits and the strain windows of paper Fig. A9."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.analysis.powerlaw import (amplitude, fit_power_law, fixed_window, nanmean,
                                        pooled_exponent, row_slopes, size_window)
from lmpfiber.errors import ParameterError


def test_fit_power_law_is_exact_on_a_power_law():
    x = np.geomspace(1e-3, 1, 20)
    assert fit_power_law(x, 3 * x ** 0.8) == pytest.approx((0.8, 3.0))
    assert amplitude(x, 3 * x ** 0.8, 0.8) == pytest.approx(3.0)
    s, a = fit_power_law(x[:2], x[:2])
    assert np.isnan(s) and np.isnan(a)
    assert fit_power_law(np.array([10, 20]), np.array([1.0, 0.25]), min_points=2)[0] == \
        pytest.approx(-2.0)


def test_row_slopes_match_polyfit_on_each_masked_row():
    rng = np.random.default_rng(0)
    x = np.geomspace(1e-4, 1, 30)
    y = np.exp(rng.normal(size=(5, 30))) * x ** np.arange(1, 6)[:, None]
    y[2, 5] = -1.0  # left out: not positive
    mask = rng.random((5, 30)) > 0.3
    got = row_slopes(np.log(x), y, mask)
    for i in range(5):
        ok = mask[i] & (y[i] > 0)
        assert got[i] == pytest.approx(np.polyfit(np.log(x[ok]), np.log(y[i, ok]), 1)[0])
    assert np.isnan(row_slopes(np.log(x), y, np.zeros(30, bool))).all()


def test_windows():
    excess = np.geomspace(1e-3, 1, 25)
    inside = size_window(excess, np.array([10, 100]), 1.0)
    assert np.all((excess[inside[0]] * 10 > 1) & (excess[inside[0]] * 10 < 30))
    assert inside[1].sum() > inside[0].sum()
    assert (np.abs(excess[fixed_window(excess)]) >= 0.055).all()
    with pytest.raises(ParameterError, match="nu"):
        size_window(excess, np.array([10]), 0.0)
    means = {W: 2 * excess ** 0.7 for W in (10, 100)}  # critical regime: W-free
    assert pooled_exponent(excess, means, 1.0) == pytest.approx(0.7)
    assert np.isnan(nanmean(np.array([np.nan])))
