"""phi of bend-stabilized networks and the Widom collapse, on synthetic ensembles."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from synthetic import bending_ensemble

from lmpfiber.analysis.bending import BendingScaling
from lmpfiber.analysis.bootstrap import Estimate
from lmpfiber.analysis.table import load_table, sweeps


def _run(n_seeds, seed, f=Estimate(0.8, 0.0), per_curve_f=None, noise=0.05):
    rows = sweeps(load_table(bending_ensemble(64, n_seeds, seed=seed, noise=noise)),
                  bending=True)
    return BendingScaling(rows, f, 1.4, per_curve_f).run(n_resamples=30, seed=2).results


@pytest.fixture(scope="module")
def large():
    return _run(16, seed=4)


def test_phi_is_recovered_within_its_bootstrap_error(large):
    for key in ("phi", "phi_collapse"):
        e = large[key]
        assert 0 < e.error < 0.05, key
        assert abs(e.value - 2.6) < 3 * e.error, (key, e.value, e.error)
    assert large.phi_minus_f.value == pytest.approx(1.8, abs=0.02)
    assert large.S_widom < 2
    assert np.isnan(large.phi_own_f.value)  # no central-force f per curve given


def test_phi_error_shrinks_with_more_samples_and_carries_the_error_of_f(large):
    small = _run(4, seed=5)
    assert large.phi.error < 0.75 * small.phi.error
    with_f = _run(16, seed=4, f=Estimate(0.8, 0.05))
    assert with_f.phi.error == pytest.approx(np.hypot(large.phi.error, 0.05))


def test_each_sample_may_use_its_own_f():
    keys = bending_ensemble(64, 4, seed=6)[["W", "seed", "direction"]].drop_duplicates()
    own = keys.assign(f_size=0.9)  # each sample's central-force f: 0.1 above the ensemble's
    r = _run(4, seed=6, per_curve_f=own)
    assert r.phi_own_f.value == pytest.approx(r.phi.value + 0.1, abs=1e-9)
    assert r.per_curve["phi_own_f"].to_numpy() == pytest.approx(
        r.per_curve["phi"].to_numpy() + 0.1)
    assert isinstance(r.per_curve, pd.DataFrame) and set(r.per_curve["kappa"]) == {1e-5, 1e-4}


def test_one_kappa_and_one_size_allow_no_widom_collapse():
    rows = bending_ensemble(64, 3, kappas=(1e-5,), seed=7)
    r = BendingScaling(sweeps(load_table(rows), bending=True), Estimate(0.8, 0.0),
                       1.4).run(n_resamples=10).results
    assert np.isnan(r.phi_collapse.value)
    assert r.phi.value == pytest.approx(2.6, abs=0.05)
