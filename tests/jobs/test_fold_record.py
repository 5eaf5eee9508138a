"""A sample run with Protocol(search="fold"): its record says which definition gamma_c is, and
its journal (the ``fold`` rows included) replays to the same table."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd
import pytest

from lmpfiber.jobs import SampleJob
from lmpfiber.protocol import preset
from lmpfiber.records import read_journal, read_record

FOLD_KEYS = {"gamma_fold", "gamma_threshold", "K_fold", "stable", "residual", "imbalance",
             "handover", "steps", "newton", "factorizations", "cpu_seconds"}


def test_fold_record_names_its_definition_and_its_journal_replays(tmp_path):
    paper = preset("paper")
    job = SampleJob(model="triangular", params={"W": 8, "z": 3.3, "seed": 2},
                    protocol=replace(paper.protocol, search="fold"), minimizer=paper.minimizer,
                    directions=(1,))
    journal = tmp_path / "run.journal"
    first = job.run(journal=journal)
    critical = first.metadata["critical"]["+1"]
    assert critical["search"] == "fold" and set(critical["fold"]) == FOLD_KEYS
    assert critical["gamma_c"] == critical["fold"]["gamma_fold"] and critical["fold"]["stable"]
    assert critical["gamma_lo"] <= critical["fold"]["gamma_threshold"]
    cpu = first.metadata["cpu_time"]
    assert cpu["fold"] > 0 and cpu["bisection"] == 0
    _, entries = read_journal(journal)
    assert sum(e.get("row", {}).get("phase") == "fold" for e in entries) == 1
    replayed = job.run(journal=journal)  # every state from the journal, none relaxed again
    pd.testing.assert_frame_equal(replayed.table.drop(columns=["seconds", "cpu_seconds"]),
                                  first.table.drop(columns=["seconds", "cpu_seconds"]))
    path, _ = job.write(tmp_path / "records")
    meta = read_record(path).metadata
    assert meta["critical"]["+1"]["search"] == "fold"
    assert meta["critical"]["+1"]["fold"]["K_fold"] == pytest.approx(
        critical["fold"]["K_fold"], rel=1e-12)
