"""The tidy table: reading it, the per-curve samples, the equal-excess binning."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import lmpfiber.records
from lmpfiber.analysis.table import curves, excess_bins, load_table, missing, samples, sweeps
from lmpfiber.errors import DataFileError, ParameterError


def _table():
    rows = []
    for seed, gc in ((1, 0.3), (2, 0.25)):
        for d in (1, -1):
            for phase, ex in (("bisection", -1e-3), ("sweep", 1e-6), ("sweep", 1e-3),
                              ("sweep", 1.0)):
                rows.append({"W": 10, "seed": seed, "direction": d, "gamma_c": d * gc,
                             "K_c": 0.02 * seed, "rho": 2.0, "phase": phase, "excess": ex,
                             "K": 0.02 * seed + ex, "psi": 0.0 if ex < 0 else 0.4 + ex / 2,
                             "model": "triangular"})
    return pd.DataFrame(rows)


def test_load_table_round_trips_csv_and_parquet(tmp_path):
    table = _table()
    table.to_csv(tmp_path / "t.csv", index=False)
    table.to_parquet(tmp_path / "t.parquet", index=False)
    for source in (table, tmp_path / "t.csv", tmp_path / "t.parquet"):
        got = load_table(source)
        assert got["kappa"].eq(0.0).all() and got["dim"].eq(2).all() and got["z"].isna().all()
        pd.testing.assert_frame_equal(got[table.columns], table, check_dtype=False)


def test_load_table_errors_name_the_source(tmp_path):
    with pytest.raises(DataFileError, match="source: the table lacks the column.*gamma_c"):
        load_table(_table().drop(columns="gamma_c"))
    with pytest.raises(DataFileError, match="source: no such file"):
        load_table(tmp_path / "absent.parquet")
    (tmp_path / "t.txt").write_text("x")
    with pytest.raises(DataFileError, match=r"neither a folder nor a \.parquet/\.csv"):
        load_table(tmp_path / "t.txt")


def test_a_list_of_tables_is_one_table_and_a_curve_may_come_from_one_only(tmp_path):
    packing = _table().assign(model="packing")
    packing.to_parquet(tmp_path / "p.parquet", index=False)
    both = load_table([_table(), tmp_path / "p.parquet"])
    assert len(both) == 2 * len(packing)
    pd.testing.assert_frame_equal(both[both["model"] == "packing"].reset_index(drop=True),
                                  load_table(packing))
    with pytest.raises(DataFileError, match="same curve is in two of the tables.*seed = 1"):
        load_table([_table(), _table()])
    with pytest.raises(DataFileError, match="an empty list"):
        load_table([])


def test_phantomized_triangular_networks_are_a_model_of_their_own():
    both = load_table([_table().assign(phantom=False), _table().assign(phantom=True)])
    assert sorted(both["model"].unique()) == ["phantomized triangular", "triangular"]
    assert load_table(_table().assign(phantom=False))["model"].eq("triangular").all()


def test_a_folder_is_read_by_load_records(tmp_path, monkeypatch):
    seen = []

    def fake(path):
        seen.append(path)
        return _table()

    monkeypatch.setattr(lmpfiber.records, "load_records", fake, raising=False)
    assert len(load_table(tmp_path)) == len(_table())
    assert seen == [tmp_path]


def test_samples_take_psi_c_at_the_first_sweep_state():
    s = samples(load_table(_table()))
    assert len(s) == 4
    assert s["abs_gamma_c"].tolist() == pytest.approx([0.3, 0.3, 0.25, 0.25])
    assert s["psi_c"].tolist() == pytest.approx([0.4 + 0.5e-6] * 4)
    assert s["Kc_over_rho"].tolist() == pytest.approx([0.01, 0.01, 0.02, 0.02])


def test_sweeps_keep_rigid_central_force_states():
    t = load_table(_table())
    assert sweeps(t)["excess"].min() == 1e-6
    assert len(sweeps(t)) == 12
    assert sweeps(t, bending=True).empty
    assert missing(t, ["K", "dGamma"]) == ["dGamma"]


def test_curves_bin_nearly_equal_excess_together():
    t = load_table(_table())
    rows = sweeps(t).copy()
    rows.loc[rows["seed"] == 2, "excess"] *= 1.001  # round-off of gamma - gamma_c
    c = curves(rows, "K")
    assert c.excess.tolist() == pytest.approx([1e-6, 1e-3, 1.0], rel=1e-3)
    assert c.values.shape == (4, 3)
    assert c.keys[["seed", "direction"]].values.tolist() == [[1, -1], [1, 1], [2, -1], [2, 1]]
    assert c.values[0].tolist() == pytest.approx([0.02 + 1e-6, 0.021, 1.02])
    assert np.all(excess_bins(np.array([-0.1, 0.1])) != excess_bins(np.array([0.1, -0.1])))
    with pytest.raises(ParameterError, match="per_decade"):
        excess_bins(np.array([0.1]), per_decade=0)
    with pytest.raises(ParameterError, match="column"):
        curves(rows, "dGamma")


def test_the_package_imports_without_matplotlib_or_lammps():
    code = ("import sys, lmpfiber.analysis; "
            "print(sorted({'matplotlib', 'lammps'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
