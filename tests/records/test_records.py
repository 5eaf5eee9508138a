"""Sample records: round trip, integrity check, and atomicity under a simulated crash."""

from __future__ import annotations

import json
import os

import numpy as np
import pandas as pd
import pytest

from lmpfiber.errors import DataFileError, ParameterError
from lmpfiber.io import atomic
from lmpfiber.records import read_record, record_exists, write_record


def table(n: int, value: float) -> pd.DataFrame:
    return pd.DataFrame({"direction": np.r_[np.ones(n, int), -np.ones(n, int)],
                         "phase": ["sweep"] * (2 * n), "gamma": np.linspace(0, 1, 2 * n),
                         "K": np.full(2 * n, value), "rigid": np.ones(2 * n, bool)})


def test_round_trip_and_json_is_plain(tmp_path):
    path = tmp_path / "s.json"
    meta = {"critical": {1: {"gamma_c": np.float64(0.27), "K_c": float("nan")}},
            "edges": np.array([0.0, 1.0]), "n": np.int64(3)}
    write_record(path, table(3, 0.5), meta)
    rec = read_record(path)
    pd.testing.assert_frame_equal(rec.table, table(3, 0.5))
    assert rec.metadata["critical"] == {"1": {"gamma_c": 0.27, "K_c": None}}
    assert rec.metadata["edges"] == [0.0, 1.0] and rec.metadata["n"] == 3
    assert rec.metadata["table"]["rows"] == 6
    json.loads(path.read_text())  # strict JSON: no NaN
    assert [p.name for p in tmp_path.iterdir() if p.suffix == ".parquet"] == \
        [rec.metadata["table"]["file"]]


def test_rewrite_replaces_table_and_keeps_other_samples(tmp_path):
    write_record(tmp_path / "s.json", table(2, 1.0), {})
    write_record(tmp_path / "s.x.json", table(2, 3.0), {})  # a stem that extends "s"
    write_record(tmp_path / "s.json", table(4, 2.0), {})
    assert read_record(tmp_path / "s.json").table.equals(table(4, 2.0))
    assert read_record(tmp_path / "s.x.json").table.equals(table(2, 3.0))
    assert len(list(tmp_path.glob("*.parquet"))) == 2


def test_damaged_or_missing_record_is_detected(tmp_path):
    path = tmp_path / "s.json"
    assert not record_exists(path)
    with pytest.raises(DataFileError, match="s.json"):
        read_record(path)
    write_record(path, table(2, 1.0), {})
    table_file = tmp_path / read_record(path).metadata["table"]["file"]
    data = bytearray(table_file.read_bytes())
    data[-20] ^= 0xFF
    table_file.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match="SHA-256"):
        read_record(path)
    assert not record_exists(path)
    table_file.unlink()
    assert not record_exists(path)
    with pytest.raises(ParameterError, match="^path:"):
        write_record(tmp_path / "s.parquet", table(1, 1.0), {})


@pytest.mark.parametrize("crash_on", [".parquet", ".json"])
def test_crash_leaves_old_record_or_none(tmp_path, monkeypatch, crash_on):
    real_replace = os.replace

    def crashing_replace(src, dst):
        if str(dst).endswith(crash_on):
            raise KeyboardInterrupt("killed")  # the run dies before the rename
        real_replace(src, dst)

    fresh, old = tmp_path / "fresh.json", tmp_path / "old.json"
    write_record(old, table(2, 1.0), {"v": 1})
    monkeypatch.setattr(atomic.os, "replace", crashing_replace)
    for path in (fresh, old):
        with pytest.raises(KeyboardInterrupt):
            write_record(path, table(5, 9.0), {"v": 2})
    monkeypatch.undo()
    assert not record_exists(fresh) and not fresh.exists()
    rec = read_record(old)
    assert rec.metadata["v"] == 1 and rec.table.equals(table(2, 1.0))
    assert not list(tmp_path.glob(".*.tmp"))  # temporary files are cleaned up
