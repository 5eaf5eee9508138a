"""The journal file holds data only: frames of JSON + npz; a torn last frame is cut off with a
notice, a damaged one with whole frames after it is refused, an old pickled journal is refused
without being unpickled, and a resume says so."""

from __future__ import annotations

import logging
import pickle
from pathlib import Path

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsState
from lmpfiber.errors import DataFileError, SettingsMismatchError
from lmpfiber.provenance import code_digest
from lmpfiber.records import Journal, read_journal, write_journal

HEADER = {"protocol": {"bisections": 6, "settle": None}, "directions": (1, -1), "network": "ab"}


class Marker:
    def __init__(self, path: Path):
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


def _entry(k: int) -> dict:
    return {"row": {"gamma": 0.01 * k, "phase": "bracketing", "psi": np.float64(0.5)},
            "forces": np.linspace(-1, 1, 7), "rigid": bool(k % 2),
            "state": LammpsState(0.01 * k, 0.5, np.arange(6.0).reshape(3, 2))}


def test_entries_come_back_as_written(tmp_path, caplog):
    path = tmp_path / "sub" / "run.journal"
    journal = Journal(path, HEADER)
    for k in range(3):
        journal.append(_entry(k))
    header, entries = read_journal(path)
    assert header == HEADER and len(entries) == 3
    assert all(e["code"] == code_digest() for e in entries)
    assert entries[2]["state"].tilt == 0.5 and entries[1]["rigid"] is True
    np.testing.assert_array_equal(entries[0]["forces"], np.linspace(-1, 1, 7))
    with caplog.at_level(logging.INFO, logger="lmpfiber"):
        again = Journal(path, HEADER)
    assert len(again.replay) == 3
    assert "resuming, 3 relaxed states journaled are replayed" in caplog.text
    with pytest.raises(SettingsMismatchError, match="^journal: .*belongs to another run"):
        Journal(path, {**HEADER, "directions": (1,)})


def test_every_torn_tail_is_cut_off_with_a_notice(tmp_path, caplog):
    """A kill at any byte of an entry's write: the entries before it replay, the torn bytes
    are cut from the file, and what is appended next reads back (by a reader and a resume)."""
    path = tmp_path / "run.journal"
    journal = Journal(path, HEADER)
    journal.append(_entry(0))
    whole = path.read_bytes()
    journal.append(_entry(1))
    data = path.read_bytes()
    for cut in range(len(whole) + 1, len(data)):
        path.write_bytes(data[:cut])
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="lmpfiber"):
            assert len(Journal(path, HEADER).replay) == 1
        assert path.read_bytes() == whole
        assert "cut off a torn last entry" in caplog.text
    path.write_bytes(whole + b"foreign bytes at the end")
    resumed = Journal(path, HEADER)
    assert len(resumed.replay) == 1 and path.read_bytes() == whole
    resumed.append(_entry(2))
    assert [e["row"]["gamma"] for e in read_journal(path)[1]] == [0.0, 0.02]
    assert [e["row"]["gamma"] for e in Journal(path, HEADER).replay] == [0.0, 0.02]


def test_a_damaged_frame_before_whole_ones_is_refused(tmp_path):
    path = tmp_path / "run.journal"
    journal = Journal(path, HEADER)
    for k in range(3):
        journal.append(_entry(k))
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF  # a flipped byte in the middle entry
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=r"run.journal: damaged at byte \d+ \(entry 2\)"):
        Journal(path, HEADER)
    assert path.read_bytes() == bytes(data)  # left as it was


def test_pickled_and_foreign_journals_are_refused_unread(tmp_path):
    marker = tmp_path / "EXECUTED"
    old = tmp_path / "old.journal"
    old.write_bytes(pickle.dumps(HEADER) + pickle.dumps({"x": Marker(marker)}))
    with pytest.raises(DataFileError, match="old.journal: a journal in the pickled format"):
        Journal(old, HEADER)
    crafted = tmp_path / "crafted.journal"
    crafted.write_bytes(pickle.dumps(Marker(marker)))
    with pytest.raises(DataFileError, match="pickled format"):
        read_journal(crafted)
    foreign = tmp_path / "foreign.journal"
    foreign.write_text("LMPJ but no journal")
    with pytest.raises(DataFileError, match="foreign.journal: not an lmpfiber journal"):
        Journal(foreign, HEADER)
    empty = tmp_path / "empty.journal"
    empty.write_bytes(b"")
    with pytest.raises(DataFileError, match="empty.journal: empty file"):
        Journal(empty, HEADER)
    assert not marker.exists()


def test_write_journal_is_atomic_and_exact(tmp_path):
    path = tmp_path / "j"
    entries = [_entry(k) | {"code": "c"} for k in range(2)]
    write_journal(path, HEADER, entries)
    header, back = read_journal(path)
    assert header == HEADER and [e["row"] for e in back] == [e["row"] for e in entries]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["j"]
