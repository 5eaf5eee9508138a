"""Data-only serialization: exact round trips, and crafted archives refused without running
anything."""

from __future__ import annotations

import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

from lmpfiber.engines.base import StepResult
from lmpfiber.engines.lammps import LammpsState
from lmpfiber.engines.reference import ReferenceShear  # noqa: F401  (registers ReferenceState)
from lmpfiber.errors import DataFileError, ParameterError
from lmpfiber.io.data_codec import DATA_CLASSES, decode, encode


class Marker:
    """Unpickling this creates ``path``."""

    def __init__(self, path: Path):
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


def test_round_trip_is_exact_with_types():
    step = StepResult(0.1 + 0.2, 1e-300, (0.0, -0.0, 1.5, 2.0 / 3.0, 0.0, 5e-324), 7, 8,
                      1e-13, 2e-14, "force tolerance", True)
    value = {"step": step, "rigid": np.bool_(True), "gamma": np.float64(0.1),
             "n": np.int64(3), "f32": np.float32(1.1), "nan": float("nan"), "inf": -np.inf,
             "tuple": (1, "a", (None, 2.5)), "list": [1, [2, 3]], "ints": {1: "one", 2: "two"},
             "$key": 1, "arrays": [np.arange(5), np.eye(2), np.array(["a", "bc"])],
             "state": LammpsState(0.25, 1.5, np.linspace(0, 1, 6).reshape(3, 2)),
             "empty": np.zeros((0, 2)), "text": "ünïcode"}
    back = decode(encode(value))
    assert back["step"] == step and type(back["step"].stress) is tuple
    for key in ("rigid", "gamma", "n", "f32"):
        assert type(back[key]) is type(value[key]) and back[key] == value[key]
    assert np.isnan(back["nan"]) and back["inf"] == -np.inf
    assert back["tuple"] == value["tuple"] and type(back["tuple"][2]) is tuple
    assert back["list"] == value["list"] and back["ints"] == value["ints"]
    assert back["$key"] == 1 and back["text"] == value["text"]
    for a, b in zip(back["arrays"], value["arrays"]):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert back["state"].gamma == 0.25 and np.array_equal(back["state"].positions,
                                                          value["state"].positions)
    assert back["empty"].shape == (0, 2)
    assert {"StepResult", "LammpsState", "ReferenceState"} <= set(DATA_CLASSES)


def test_what_is_not_data_is_refused_on_writing():
    with pytest.raises(ParameterError, match="object arrays"):
        encode({"a": np.array([object()])})
    with pytest.raises(ParameterError, match="set is not storable"):
        encode({1, 2})


def _archive(document, **arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, value=np.frombuffer(json.dumps(document).encode(), dtype=np.uint8),
             **arrays)
    return buffer.getvalue()


def test_crafted_files_are_refused_not_executed(tmp_path):
    marker = tmp_path / "EXECUTED"
    pickled = pickle.dumps(Marker(marker))
    object_array = io.BytesIO()
    np.save(object_array, np.array([Marker(marker)], dtype=object), allow_pickle=True)
    inside = io.BytesIO()
    with zipfile.ZipFile(inside, "w") as z:
        z.writestr("value.npy", object_array.getvalue())
    crafted = {
        "a pickle": pickled,
        "an object array": inside.getvalue(),
        "an object array member": _object_member(marker),
        "an unknown class": _archive({"$data": ["Path", {"args": ["/tmp"]}]}),
        "an object scalar": _archive({"$np": ["|O", 1]}),
        "a bad tag": _archive({"$array": "missing"}),
        "wrong fields": _archive({"$data": ["LammpsState", {"os": "system"}]}),
        "no archive": b"{}",
    }
    for name, data in crafted.items():
        with pytest.raises(DataFileError, match="^where: ") as info:
            decode(data, "where")
        assert "where" in str(info.value), name
    assert not marker.exists()


def _object_member(marker: Path) -> bytes:
    """An archive whose ``value`` is valid and whose array member holds pickled objects."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        z.writestr("value.npy", _npy(np.frombuffer(b'{"$array": "a0"}', dtype=np.uint8)))
        z.writestr("a0.npy", _npy(np.array([Marker(marker)], dtype=object)))
    return buffer.getvalue()


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()
