"""The tidy table of many records: columns, the catalog cache, partial and replaced records."""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest
from study_files import TINY

from lmpfiber.errors import DataFileError, ParameterError
from lmpfiber.jobs import SampleJob
from lmpfiber.models import generate
from lmpfiber.protocol import preset
from lmpfiber.records import (Record, finished_records, load_records, read_record, refresh,
                              tidy_table, write_record)
from lmpfiber.records.catalog import CATALOG, MANIFEST_KEY

FAST = preset("fast")


def _job(seed: int, **params) -> SampleJob:
    return SampleJob("triangular", {"W": 8, "z": 3.3, "seed": seed, **params},
                     protocol=replace(FAST.protocol, **TINY), minimizer=FAST.minimizer)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """A folder with the records of seeds 1 and 2 (W = 8, z = 3.3)."""
    folder = tmp_path_factory.mktemp("records")
    for seed in (1, 2):
        _job(seed).write(folder)
    return folder


@pytest.fixture
def folder(source, tmp_path):
    """A fresh copy of :func:`source`."""
    return shutil.copytree(source, tmp_path / "runs")


def test_one_row_per_state_and_direction_with_the_sample_columns(folder):
    table = load_records(folder)
    record = read_record(folder / "triangular_W8_z3.3_seed1.json")
    net = generate("triangular", W=8, z=3.3, seed=1)
    rows = table[table["seed"] == 1]
    initial = (record.table["direction"] == 0).sum()
    assert initial == 1 and len(rows) == len(record.table) + 1  # the initial state twice
    assert set(rows["direction"]) == {1, -1}
    expected = {"model": "triangular", "W": 8, "z": 3.3, "cut": True, "phantom": False,
                "dim": 2, "kappa": 0.0, "mu": 1.0, "n_nodes": net.n_nodes,
                "n_bonds": net.n_bonds}
    for column, value in expected.items():
        assert (rows[column] == value).all(), column
    assert rows["statepoint"].isna().all()
    assert rows["rho"].iloc[0] == pytest.approx(net.length_density, rel=1e-15)
    assert rows["z_network"].iloc[0] == pytest.approx(2 * net.n_bonds / net.n_nodes, rel=1e-15)
    for d in (1, -1):
        c = record.metadata["critical"][f"{d:+d}"]
        mine = rows[rows["direction"] == d]
        assert (mine["gamma_c"] == c["gamma_c"]).all() and (mine["K_c"] == c["K_c"]).all()
        first = mine.iloc[0]
        assert first["phase"] == "initial" and first["gamma"] == 0
        assert first["excess"] == pytest.approx(-abs(c["gamma_c"]), rel=1e-15)
        own = record.table[record.table["direction"] == d].reset_index(drop=True)
        np.testing.assert_array_equal(mine["gamma"].iloc[1:], own["gamma"])
        np.testing.assert_array_equal(mine["K"].iloc[1:], own["K"])
    np.testing.assert_array_equal(rows["sigma"], rows["sigma_xy"])
    for column in record.table.columns:  # every column of the record table
        assert column in table.columns


def test_a_three_dimensional_record_takes_sigma_xz():
    table = pd.DataFrame({"direction": [0, 1], "phase": ["initial", "sweep"],
                          "gamma": [0.0, 0.6], "gamma_c": [math.nan, 0.5],
                          "excess": [math.nan, 0.1], "sigma_xy": [0.0, 1.0],
                          "sigma_xz": [0.0, 2.0]})
    meta = {"network": {"model": "packing", "W": 6, "seed": 3, "z": None, "dim": 3,
                        "n_nodes": 10, "n_bonds": 16, "z_network": 3.2},
            "engine": {"mu": 2.0}, "critical": {"+1": {"gamma_c": 0.5, "K_c": None}}}
    tidy = tidy_table(Record(table, meta), "abc")
    assert list(tidy["sigma"]) == [0.0, 2.0] and list(tidy["direction"]) == [1, 1]
    assert math.isnan(tidy["z"].iloc[0]) and tidy["K_c"].isna().all()
    assert tidy["rho"].isna().all() and (tidy["mu"] == 2.0).all()
    assert (tidy["statepoint"] == "abc").all()


def test_the_catalog_is_written_and_kept_up_to_date(folder):
    first = load_records(folder)
    catalog = folder / CATALOG
    names = json.loads(pq.read_schema(catalog).metadata[MANIFEST_KEY])
    assert sorted(names) == sorted(finished_records(folder).values())
    mtime = catalog.stat().st_mtime_ns
    again = load_records(folder)
    assert catalog.stat().st_mtime_ns == mtime  # current: not rewritten
    pd.testing.assert_frame_equal(first, again)
    _job(3).write(folder)
    grown = load_records(folder)
    assert sorted(set(grown["seed"])) == [1, 2, 3]
    assert len(json.loads(pq.read_schema(catalog).metadata[MANIFEST_KEY])) == 3
    pd.testing.assert_frame_equal(load_records(folder, cache=False).sort_values(
        ["seed", "direction", "gamma"], ignore_index=True),
        grown.sort_values(["seed", "direction", "gamma"], ignore_index=True))


def test_a_replaced_record_replaces_its_rows(folder):
    load_records(folder)
    path = folder / "triangular_W8_z3.3_seed2.json"
    record = read_record(path)
    changed = record.table.assign(energy=record.table["energy"] + 1.0)
    write_record(path, changed, record.metadata)
    table = load_records(folder)
    mine = table[(table["seed"] == 2) & (table["phase"] != "initial")]
    np.testing.assert_array_equal(np.sort(mine["energy"]),
                                  np.sort(changed["energy"][changed["direction"] != 0]))
    assert len(table) == len(load_records(folder, cache=False))


def test_a_partial_record_is_not_finished(folder):
    """A table without its JSON (killed between the two writes), a second table of a record
    being rewritten and temporary files are no records."""
    table = next(folder.glob("triangular_W8_z3.3_seed1.*.parquet"))
    shutil.copy(table, folder / "triangular_W8_z3.3_seed9.0123456789abcdef.parquet")
    shutil.copy(table, folder / "triangular_W8_z3.3_seed1.fedcba9876543210.parquet")
    shutil.copy(table, folder / f".{table.name}.1234.tmp")
    found = finished_records(folder)
    assert found == {"triangular_W8_z3.3_seed1": table.name,
                     "triangular_W8_z3.3_seed2": found["triangular_W8_z3.3_seed2"]}
    assert sorted(set(load_records(folder)["seed"])) == [1, 2]


def test_columns_and_filter_select(folder):
    table = load_records(folder, columns=["seed", "direction", "excess", "K"],
                         filter=ds.field("phase") == "sweep")
    assert list(table.columns) == ["seed", "direction", "excess", "K"]
    full = load_records(folder)
    assert len(table) == (full["phase"] == "sweep").sum()
    with pytest.raises(ParameterError, match="columns: no column Kc"):
        load_records(folder, columns=["Kc"])


def test_statepoint_folders_of_a_store_and_explicit_records(folder, tmp_path):
    store = tmp_path / "store"
    for name, seed in (("aaaa", 1), ("bbbb", 2)):
        (store / name).mkdir(parents=True)
        (store / name / "statepoint.json").write_text("{}")
        for f in folder.glob(f"triangular_W8_z3.3_seed{seed}*"):
            shutil.copy(f, store / name)
    table = load_records(store)
    assert table.groupby("statepoint")["seed"].unique().map(list).to_dict() == {
        "aaaa": [1], "bbbb": [2]}
    assert (store / "aaaa" / CATALOG).is_file()
    one = load_records([store / "bbbb" / "triangular_W8_z3.3_seed2.json"])
    assert set(one["statepoint"]) == {"bbbb"} and len(one) == (table["seed"] == 2).sum()


def test_missing_source_a_foreign_file_and_an_empty_folder(tmp_path):
    with pytest.raises(DataFileError, match="missing: no such record or folder"):
        load_records(tmp_path / "missing")
    (tmp_path / "table.csv").write_text("a\n")
    with pytest.raises(DataFileError, match="table.csv: not a record"):
        load_records(tmp_path / "table.csv")
    (tmp_path / "table.csv").unlink()
    assert load_records(tmp_path).empty
    assert refresh(tmp_path) is None


def test_a_damaged_record_is_left_out_with_a_warning(folder):
    table = next(folder.glob("triangular_W8_z3.3_seed2.*.parquet"))
    table.write_bytes(b"not parquet")
    with pytest.warns(UserWarning, match="seed2.json"):
        loaded = load_records(folder)
    assert set(loaded["seed"]) == {1}
