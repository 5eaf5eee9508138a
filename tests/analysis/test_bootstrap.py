"""Stratified bootstrap over seeds within each W."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from lmpfiber.analysis.bootstrap import bootstrap_units, seed_units
from lmpfiber.errors import ParameterError


def _keys(counts):
    return pd.DataFrame([{"W": W, "seed": s, "direction": d}
                         for W, n in counts.items() for s in range(n) for d in (1, -1)])


def test_error_of_a_mean_is_its_standard_error():
    rng = np.random.default_rng(3)
    keys = _keys({10: 60})
    x = rng.normal(1.0, 0.5, 60).repeat(2)  # both directions of a seed share the value
    units = seed_units(keys)
    (est,) = bootstrap_units(units, lambda p: x[p].mean(), n_resamples=400, seed=1)
    assert est.value == pytest.approx(x.mean())
    assert est.error == pytest.approx(x[::2].std(ddof=1) / np.sqrt(60), rel=0.15)
    assert est.low < est.value < est.high


def test_resamples_keep_the_number_of_seeds_of_each_size():
    keys = _keys({10: 5, 20: 3, 40: 1})
    units = seed_units(keys)
    W = keys["W"].to_numpy()

    def counts(p):
        return np.array([np.sum(W[p] == w) for w in (10, 20, 40)], dtype=float)

    est = bootstrap_units(units, counts, n_resamples=30, seed=0)
    assert [e.value for e in est] == [10, 6, 2]
    assert [e.error for e in est] == [0, 0, 0]


def test_single_seed_sizes_enter_every_resample_and_seed_fixes_the_draw():
    keys = _keys({10: 4, 20: 1})
    units = seed_units(keys)
    x = np.arange(len(keys), dtype=float)
    one = bootstrap_units(units, lambda p: x[p].mean(), n_resamples=50, seed=7)
    two = bootstrap_units(units, lambda p: x[p].mean(), n_resamples=50, seed=7)
    assert one == two
    only = seed_units(_keys({20: 1}))
    (est,) = bootstrap_units(only, lambda p: x[:2][p].mean(), n_resamples=5)
    assert est.value == 0.5 and np.isnan(est.error)


def test_failed_resamples_are_counted_not_averaged():
    units = seed_units(_keys({10: 6}))
    (est,) = bootstrap_units(units, lambda p: np.nan if 0 in p else 1.0, n_resamples=60, seed=2)
    assert 0 < est.failed < 60
    assert est.error == 0


def test_bad_arguments():
    units = seed_units(_keys({10: 3}))
    with pytest.raises(ParameterError, match="n_resamples"):
        bootstrap_units(units, lambda p: 1.0, n_resamples=1)
    with pytest.raises(ParameterError, match="units"):
        bootstrap_units(seed_units(pd.DataFrame({"W": [], "seed": []})), lambda p: 1.0)
