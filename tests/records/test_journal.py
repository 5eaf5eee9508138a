"""The journal file on its own: header, durable appends, a torn last entry cut off (the file
reads whole afterwards), refusal of another run's journal, and the code stamp of entries."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.errors import MixedCodeWarning, ParameterError
from lmpfiber.provenance import code_digest
from lmpfiber.records import journal as journal_module
from lmpfiber.records.journal import UNRECORDED, Journal, fingerprint

HEADER = {"protocol": {"bisections": 6}, "directions": (1, -1), "network": "abc"}


def entries_on_disk(path) -> list:
    """Every pickle in the file after the header; fails on bytes that are not one."""
    found = []
    with open(path, "rb") as f:
        assert pickle.load(f) == HEADER
        while f.tell() < path.stat().st_size:
            found.append(pickle.load(f))
    return found


def test_new_journal_holds_the_header_and_appends(tmp_path):
    path = tmp_path / "deep" / "run.journal"  # the folder is made
    j = Journal(path, HEADER)
    assert not j.replay and entries_on_disk(path) == []
    assert not list(path.parent.glob("*.tmp"))  # header written atomically
    j.append({"row": 1})
    j.append({"row": 2, "code": "ignored"})
    assert entries_on_disk(path) == [{"row": 1, "code": code_digest()},
                                     {"row": 2, "code": code_digest()}]
    again = Journal(path, HEADER)
    assert list(again.replay) == entries_on_disk(path)


@pytest.mark.parametrize("torn", [b"\x80\x05\x95torn", b"\x80", b"garbage that is no pickle"])
def test_a_torn_last_entry_is_cut_off(tmp_path, torn):
    path = tmp_path / "run.journal"
    j = Journal(path, HEADER)
    j.append({"row": 1})
    whole = path.stat().st_size
    with open(path, "ab") as f:  # a kill while writing the next entry
        f.write(torn)
    j = Journal(path, HEADER)
    assert list(j.replay) == [{"row": 1, "code": code_digest()}]
    assert path.stat().st_size == whole  # the torn bytes are gone from the file
    j.append({"row": 2})  # ... so what follows is readable, by a reader and by a resume
    assert [e["row"] for e in entries_on_disk(path)] == [1, 2]
    assert [e["row"] for e in Journal(path, HEADER).replay] == [1, 2]


def test_a_kill_at_any_byte_of_an_entry_leaves_the_entries_before(tmp_path):
    """Every prefix of an entry (a kill at any byte of its write) is dropped, none is
    mistaken for an entry or raises something else."""
    path = tmp_path / "run.journal"
    j = Journal(path, HEADER)
    j.append({"row": 1})
    whole = path.stat().st_size
    j.append({"row": {"gamma": 0.25, "phase": "bisection", "stop": "force tolerance"},
              "forces": np.linspace(-1.0, 1.0, 6), "state": (0.25, 1.5, np.eye(2))})
    data = path.read_bytes()
    for cut in range(whole, len(data)):
        path.write_bytes(data[:cut])
        assert [e["row"] for e in Journal(path, HEADER).replay] == [1]
        assert path.stat().st_size == whole


def test_another_run_or_no_journal_is_refused(tmp_path):
    path = tmp_path / "run.journal"
    Journal(path, HEADER).append({"row": 1})
    size = path.stat().st_size
    with pytest.raises(ParameterError, match="^journal: .*run.journal belongs to another run"):
        Journal(path, {**HEADER, "directions": (1,)})
    assert path.stat().st_size == size  # left as it was
    # ``complete`` fills in what an older writer left out before comparing
    old = {k: v for k, v in HEADER.items() if k != "network"}
    older = tmp_path / "old.journal"
    Journal(older, old)
    j = Journal(older, HEADER, complete=lambda found: {**found, "network": "abc"})
    assert not j.replay
    with pytest.raises(ParameterError, match="belongs to another run"):
        Journal(older, HEADER)
    empty = tmp_path / "empty.journal"
    empty.write_bytes(b"")
    with pytest.raises(ParameterError, match="^journal: .*empty.journal is not a journal"):
        Journal(empty, HEADER)


def test_entries_of_other_code_warn_and_keep_their_stamp(tmp_path, monkeypatch):
    path = tmp_path / "run.journal"
    Journal(path, HEADER).append({"row": 1})
    with open(path, "ab") as f:  # an entry from before entries named their code
        pickle.dump({"row": 2}, f)
    with pytest.warns(MixedCodeWarning, match=UNRECORDED):
        j = Journal(path, HEADER)
    assert [e.get("code") for e in j.replay] == [code_digest(), None]
    monkeypatch.setattr(journal_module, "code_digest", lambda: "edited")
    with pytest.warns(MixedCodeWarning, match=f"resumed by lmpfiber code edited.*"
                                              f"{code_digest()}"):
        Journal(path, HEADER)
    monkeypatch.undo()
    clean = tmp_path / "clean.journal"
    Journal(clean, HEADER).append({"row": 1})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Journal(clean, HEADER)  # one code throughout: no warning


def test_fingerprint_names_the_network():
    pos = [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]
    net = Network(pos, Box((10.0, 10.0)), [[0, 1], [1, 2]], [1.0, 1.0])
    fp = fingerprint(net)
    assert len(fp) == 64 and int(fp, 16) >= 0
    assert fingerprint(Network(pos, Box((10.0, 10.0)), [[0, 1], [1, 2]], [1.0, 1.0])) == fp
    for other in (net.with_positions(net.positions + 1e-9),
                  net.with_positions(net.positions, Box((10.0, 10.0), (0.5, 0.0, 0.0))),
                  Network(pos, net.box, [[0, 1], [0, 2]], [1.0, 1.0]),
                  Network(pos, net.box, [[0, 1], [1, 2]], [1.0, 1.1])):
        assert fingerprint(other) != fp
