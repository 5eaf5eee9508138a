"""The journal of a run on its own terms (its file format: test_journal_format.py): which run a
journal belongs to, an older header completed before the comparison, the code stamp of each
entry, and the network fingerprint."""

from __future__ import annotations

import pytest

from lmpfiber import Box, Network
from lmpfiber.errors import SettingsMismatchError
from lmpfiber.provenance import code_digest
from lmpfiber.records import Journal, fingerprint, read_journal

HEADER = {"protocol": {"bisections": 6}, "directions": [1, -1], "network": "abc"}


def test_another_run_is_refused_and_its_journal_left_as_it_was(tmp_path):
    path = tmp_path / "run.journal"
    Journal(path, HEADER).append({"row": 1})
    data = path.read_bytes()
    for other in ({**HEADER, "directions": [1]}, {**HEADER, "network": "abd"},
                  {k: v for k, v in HEADER.items() if k != "network"}):
        with pytest.raises(SettingsMismatchError, match=f"^journal: {path} belongs to another "
                                                        "run"):
            Journal(path, other)
        assert path.read_bytes() == data


def test_complete_fills_in_what_an_older_writer_left_out(tmp_path):
    """``complete`` maps the header found to today's form before it is compared: the older
    header matches through it, and only through it."""
    older = tmp_path / "old.journal"
    Journal(older, {k: v for k, v in HEADER.items() if k != "network"}).append({"row": 1})
    j = Journal(older, HEADER, complete=lambda found: {**found, "network": "abc"})
    assert [e["row"] for e in j.replay] == [1]
    with pytest.raises(SettingsMismatchError, match="belongs to another run"):
        Journal(older, HEADER)
    with pytest.raises(SettingsMismatchError, match="belongs to another run"):
        Journal(older, HEADER, complete=lambda found: {**found, "network": "other"})


def test_each_entry_is_stamped_with_the_code_that_appended_it(tmp_path):
    """The stamp replaces a ``code`` the caller passed: an entry names the code that wrote it."""
    path = tmp_path / "run.journal"
    j = Journal(path, HEADER)
    j.append({"row": 1})
    j.append({"row": 2, "code": "not this"})
    assert read_journal(path)[1] == [{"row": 1, "code": code_digest()},
                                     {"row": 2, "code": code_digest()}]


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
