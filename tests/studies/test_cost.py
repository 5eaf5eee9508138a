"""The cost model: power-law fits, their fallbacks, the calibration table, list scheduling."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from lmpfiber.records import write_record
from lmpfiber.studies import (CostModel, Statepoint, Store, makespan, measured_samples,
                              study_from_dict)
from lmpfiber.studies.cost import (COLUMNS, fit_power_law, read_calibration, sample_cost, sites,
                                   write_calibration)


def _rows(model: str, preset: str, sizes, a: float, b: float, noise: float = 0.0,
          seed: int = 0, dim: int = 2) -> pd.DataFrame:
    """Four samples per size W of cost a N^b (N = W^dim), with log-normal ``noise``."""
    rng = np.random.default_rng(seed)
    W = np.repeat(np.asarray(sizes, float), 4)
    cost = a * (W ** dim) ** b * np.exp(noise * rng.standard_normal(len(W)))
    return pd.DataFrame({"model": model, "preset": preset, "bending": False, "W": W,
                         "seed": np.arange(len(W)), "dim": dim, "n_nodes": W ** dim,
                         "cpu_seconds": cost, "host": "h", "load": 0.1,
                         "code": "c"})[list(COLUMNS)]


def test_a_power_law_is_recovered_with_an_honest_error():
    """Exact data give the law; over 400 noisy ensembles the exponent falls within one
    standard error of the truth about 68 % of the time."""
    N = np.repeat([256.0, 576.0, 1024.0, 2304.0], 4)
    exact = fit_power_law(N, 2e-3 * N ** 1.7, "store")
    assert exact.exponent == pytest.approx(1.7, rel=1e-12)
    assert exact(1e4) == pytest.approx(2e-3 * 1e4 ** 1.7, rel=1e-10)
    assert exact.n == 16 and exact.sizes == 4
    noise = np.exp(0.1 * np.random.default_rng(0).standard_normal((400, len(N))))
    laws = [fit_power_law(N, 2e-3 * N ** 1.7 * e, "store") for e in noise]
    within = [abs(law.exponent - 1.7) < law.exponent_err for law in laws]
    assert 0.60 < np.mean(within) < 0.76
    assert fit_power_law([400, 400], [1.0, 2.0], "store") is None


def test_store_rows_first_then_calibration_then_pooled():
    calibration = pd.concat([_rows("triangular", "paper", [16, 32], 1e-3, 1.5),
                             _rows("mikado", "paper", [16, 32], 1e-2, 1.0),
                             _rows("packing", "paper", [4, 6], 1e-2, 1.6, dim=3)])
    store = _rows("triangular", "paper", [20, 40], 5e-3, 1.5)
    costs = CostModel(store, calibration)
    own = costs.law("triangular", 2, "paper", False)
    assert own.source == "store" and own.prefactor == pytest.approx(5e-3, rel=1e-9)
    assert costs.predict(Statepoint("triangular", 30, 3.3)) == pytest.approx(
        5e-3 * 900 ** 1.5, rel=1e-9)
    other = CostModel(store.iloc[:0], calibration)
    assert other.law("mikado", 2, "paper", False).source == "calibration"
    packing3d = other.law("packing", 3, "paper", False)
    assert packing3d.exponent == pytest.approx(1.6, rel=1e-9)
    assert other.predict(Statepoint("packing", 10, 3.3, {"dim": 3})) == pytest.approx(
        1e-2 * 1000 ** 1.6, rel=1e-9)
    assert other.law("packing", 2, "paper", False).source == "pooled"  # 2D not measured
    one_size = CostModel(_rows("voronoi", "paper", [24], 0.1, 1.0), calibration)
    law = one_size.law("voronoi", 2, "paper", False)
    every = pd.concat([one_size.store_rows, calibration])
    pooled = fit_power_law(sites(every), every["cpu_seconds"], "pooled")
    assert law.source == "pooled" and law.exponent == pytest.approx(pooled.exponent)
    assert law(24 ** 2) == pytest.approx(0.1 * 24 ** 2, rel=1e-9)  # its cost at W = 24
    assert other.law("voronoi", 2, "fast", False) is None
    assert math.isnan(other.predict(Statepoint("voronoi", 24, preset="fast")))


def test_longest_first_list_scheduling():
    assert makespan([3, 5, 3, 4, 3], 2) == 10.0  # 5+3+..: LPT, not the optimum 9
    assert makespan([10, 1, 1], 4) == 10.0
    assert makespan([], 2) == 0.0


def test_measured_samples_and_the_calibration_table(tmp_path):
    study = study_from_dict({"name": "c", "preset": "fast", "seeds": 2,
                             "models": [{"model": "triangular", "W": [8, 16], "z": 3.3}]})
    store = Store(tmp_path / "store")
    store.prepare(study)
    for sp, seeds in study.samples:
        for seed in seeds:
            meta = {"network": {"seed": seed, "dim": 2, "n_nodes": sp.W ** 2},
                    "cpu_time": {"total": 0.01 * sp.W ** 2},
                    "provenance": {"generate_cpu_seconds": 0.5, "host": "node1",
                                   "load_average": 0.25},
                    "versions": {"lmpfiber_code": "abc"}}
            stem = sp.job(seed).stem
            write_record(store.folder(sp) / f"{stem}.json", pd.DataFrame({"a": [1]}), meta)
    rows = measured_samples(store)
    assert sorted(rows["cpu_seconds"]) == pytest.approx([1.14, 1.14, 3.06, 3.06], rel=1e-12)
    assert set(rows["preset"]) == {"fast"} and set(rows["host"]) == {"node1"}
    assert set(rows["load"]) == {0.25}
    path = tmp_path / "calibration.csv"
    write_calibration([store], path)
    table = read_calibration(path)
    assert list(table.columns) == list(COLUMNS) and len(table) == 4
    law = CostModel(table.iloc[:0], table).law("triangular", 2, "fast", False)
    assert law.source == "calibration" and law(16 ** 2) == pytest.approx(3.06, rel=1e-5)
    assert read_calibration(tmp_path / "none.csv").empty


def test_sample_cost_of_old_and_bending_records():
    assert sample_cost({"cpu_time": {"total": 3.0}}) == 3.0
    assert sample_cost({"cpu_time": {"central": 1.0, "bending": 2.0, "total": 3.0},
                        "provenance": {"generate_cpu_seconds": 1.0}}) == 4.0
    assert math.isnan(sample_cost({"cpu_time": {"total": None}}))


def test_the_shipped_calibration_fits_every_model_of_the_shipped_studies():
    """The table ``lmpfiber study calibrate`` made (lmpfiber/studies/calibration.csv) holds
    two sizes or more of the triangular network for both presets."""
    table = read_calibration()
    for preset in ("paper", "fast"):
        law = CostModel(table.iloc[:0], table).law("triangular", 2, preset, False)
        assert law is not None and law.source == "calibration" and law.sizes >= 2
        assert 1.0 < law.exponent < 2.5
