"""Sample records, the details: the table's name and checksum, the JSON's plain values and
layout, what a rewrite removes and keeps, and every unreadable record by its message."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
import pytest

from lmpfiber.errors import DataFileError, ParameterError
from lmpfiber.records import Record, read_record, record_exists, write_record
from lmpfiber.records.record import RECORD_FORMAT

TABLE = pd.DataFrame({"gamma": [0.0, 0.1, 0.2], "K": [np.nan, 0.5, 0.6]})


def test_table_name_and_checksum(tmp_path):
    path = write_record(tmp_path / "run.json", TABLE, {})
    assert path == tmp_path / "run.json"
    meta = json.loads(path.read_text())
    (table_file,) = tmp_path.glob("*.parquet")
    sha = hashlib.sha256(table_file.read_bytes()).hexdigest()
    assert table_file.name == f"run.{sha[:16]}.parquet"
    assert meta["table"] == {"file": table_file.name, "sha256": sha, "rows": 3}
    assert meta["format"] == RECORD_FORMAT == 1
    assert path.read_text().endswith("}\n") and '\n "format": 1,' in path.read_text()
    pd.testing.assert_frame_equal(read_record(path).table, TABLE)  # NaN in the table kept


def test_metadata_becomes_plain_json(tmp_path):
    meta = {"tuple": (1, 2.5), "nested": [np.float32(0.5), [np.int32(3), np.bool_(True)]],
            "inf": float("inf"), "-inf": -np.inf, "nan": np.float64("nan"),
            3: {"array": np.array([[1, 2], [3, 4]])}, "text": "kept", "none": None,
            "flag": False}
    write_record(tmp_path / "p.json", TABLE, meta)
    back = read_record(tmp_path / "p.json").metadata
    assert back["tuple"] == [1, 2.5] and back["nested"] == [0.5, [3, True]]
    assert type(back["nested"][1][1]) is bool and type(back["nested"][1][0]) is int
    assert back["inf"] is None and back["-inf"] is None and back["nan"] is None
    assert back["3"] == {"array": [[1, 2], [3, 4]]}
    assert (back["text"], back["none"], back["flag"]) == ("kept", None, False)
    assert "NaN" not in (tmp_path / "p.json").read_text()
    assert meta["inf"] == float("inf")  # the caller's dict is left as it was


def test_a_rewrite_removes_only_its_own_old_table(tmp_path):
    write_record(tmp_path / "s.json", TABLE, {})
    (old,) = tmp_path.glob("s.*.parquet")
    keep = [tmp_path / "s.notes.parquet", tmp_path / "s.0123456789abcdef0.parquet",
            tmp_path / "s.0123456789ABCDEF.parquet", tmp_path / "t.0123456789abcdef.parquet"]
    for other in keep:
        other.write_bytes(b"not ours")
    write_record(tmp_path / "s.json", TABLE.iloc[:2], {})
    assert not old.exists() and all(other.exists() for other in keep)
    assert read_record(tmp_path / "s.json").metadata["table"]["rows"] == 2


def test_rewriting_the_same_table_keeps_it(tmp_path):
    write_record(tmp_path / "s.json", TABLE, {"v": 1})
    write_record(tmp_path / "s.json", TABLE, {"v": 2})
    assert len(list(tmp_path.glob("s.*.parquet"))) == 1
    assert read_record(tmp_path / "s.json").metadata["v"] == 2


@pytest.mark.parametrize("damage", ["not json", "no table entry", "table entry not a dict",
                                    "table file missing"])
def test_unreadable_records_name_the_file(damage, tmp_path):
    path = write_record(tmp_path / "s.json", TABLE, {})
    meta = json.loads(path.read_text())
    if damage == "not json":
        path.write_text("{ truncated")
    elif damage == "no table entry":
        path.write_text(json.dumps({k: v for k, v in meta.items() if k != "table"}))
    elif damage == "table entry not a dict":
        path.write_text(json.dumps({**meta, "table": 5}))
    else:
        (tmp_path / meta["table"]["file"]).unlink()
    with pytest.raises(DataFileError, match=f"^{path}: not a readable lmpfiber record"):
        read_record(path)
    assert not record_exists(path)


def test_a_foreign_table_is_refused(tmp_path):
    path = write_record(tmp_path / "s.json", TABLE, {})
    other = write_record(tmp_path / "o.json", TABLE.iloc[:1], {})
    meta = json.loads(path.read_text())
    meta["table"]["file"] = json.loads(other.read_text())["table"]["file"]
    path.write_text(json.dumps(meta))
    table_path = tmp_path / meta["table"]["file"]
    with pytest.raises(DataFileError, match=f"^{table_path}: SHA-256 does not match the one in "
                                            "s.json$"):
        read_record(path)


def test_record_names_and_kappa(tmp_path):
    for bad in ("s.parquet", "s", "s.JSON"):
        with pytest.raises(ParameterError, match=r"^path: a record is named <stem>.json, got "):
            write_record(tmp_path / bad, TABLE, {})
        with pytest.raises(ParameterError, match="^path:"):
            read_record(tmp_path / bad)
    assert Record(TABLE, {}).kappa == 0.0
    assert Record(TABLE, {"bending": {}}).kappa == 0.0
    assert Record(TABLE, {"bending": {"kappa": 1e-5}}).kappa == 1e-5
    assert isinstance(Record(TABLE, {"bending": {"kappa": 1}}).kappa, float)


def test_an_intact_record_exists_and_a_filtered_table_reads_back_plain(tmp_path):
    rigid = TABLE[TABLE["gamma"] > 0.05]  # index 1, 2: not a range from 0
    path = write_record(tmp_path / "f.json", rigid, {})
    assert record_exists(path)
    back = read_record(path).table
    assert list(back.columns) == ["gamma", "K"]  # the index is not stored
    pd.testing.assert_frame_equal(back, rigid.reset_index(drop=True))
