"""The committed reproduction (results/, docs/reproduction.md) follows from its tables."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lmpfiber.analysis.pipeline import Options
from lmpfiber.analysis.report import report, table_digest
from lmpfiber.analysis.table import load_table

ROOT = Path(__file__).parents[1]
RESULTS = ROOT / "results"
#: The committed study whose report CI regenerates (the smallest table).
REGENERATED = "dilution-order"


def _options(summary: dict) -> Options:
    o = summary["options"]
    return Options(n_bootstrap=summary["bootstrap"]["n_resamples"],
                   seed=summary["bootstrap"]["seed"], nu=o["nu"],
                   collapse_range=tuple(o["collapse_range"]), coarse=o["coarse"],
                   off_critical=o["off_critical"], formats=("png",))


def test_the_report_of_a_committed_table_is_regenerated_exactly(tmp_path):
    folder = RESULTS / REGENERATED
    committed = json.loads((folder / "summary.json").read_text())
    again = report(folder / "table.parquet", tmp_path, _options(committed))
    assert again == committed
    assert (tmp_path / "report.md").read_text() == (folder / "report.md").read_text()


@pytest.mark.parametrize("study", sorted(p.parent.name for p in RESULTS.glob("*/summary.json")))
def test_every_committed_summary_belongs_to_its_table(study):
    """The summary's table digest is that of the committed table beside it."""
    folder = RESULTS / study
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["table_digest"] == table_digest(load_table(folder / "table.parquet"))


def test_the_reproduction_page_follows_from_the_committed_summaries():
    done = subprocess.run([sys.executable, "-m", "analysis.reproduction", "--check"],
                          cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, ("docs/reproduction.md is stale: python -m "
                                  "analysis.reproduction --write")
