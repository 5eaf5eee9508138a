"""The study commands that read: plan, status, table, calibrate (on a store of two samples)."""

from __future__ import annotations

import pandas as pd
import pytest
from study_files import write_study

from lmpfiber.cli import main
from lmpfiber.studies import Store, Task, load_study, run_task


@pytest.fixture(scope="module")
def study_store(tmp_path_factory):
    """(study file, store) with seeds 1, 2 of W = 8 done and seed 3 missing."""
    folder = tmp_path_factory.mktemp("cli")
    path = write_study(folder, "cli", [{"model": "triangular", "W": 8, "z": 3.3}], seeds=3)
    study, store = load_study(path), Store(folder / "store")
    store.prepare(study)
    for sp, seed in study.tasks()[:2]:
        assert run_task(Task(str(store.root), sp.id, seed, sp.job(seed))).status == "done"
    return path, store


def test_plan_counts_what_is_done_and_fits_the_store(study_store, capsys):
    path, store = study_store
    assert main(["study", "plan", str(path), "-o", str(store.root), "--workers", "3"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"study cli: 1 statepoints, 3 samples; store {store.root}"
    row = out[2].split()
    assert "triangular W=8 z=3.3 (fast+)" in out[2] and row[-6:-4] == ["3", "2"]
    assert row[-4:-2] == row[-2:]  # one sample left: its cost is the cost to run
    assert out[-2].startswith("cost triangular 2D fast: ")
    assert out[-1].startswith("to run: 1 samples, ")


def test_status_and_table(study_store, tmp_path, capsys):
    path, store = study_store
    assert main(["study", "status", str(store.root)]) == 0
    assert "3 samples: 2 done, 0 failed, 0 running, 1 missing" in capsys.readouterr().out
    out = tmp_path / "t.csv"
    assert main(["study", "table", str(store.root), "-o", str(out), "--columns",
                 "seed,direction,excess,K"]) == 0
    table = pd.read_csv(out)
    assert list(table.columns) == ["seed", "direction", "excess", "K"]
    assert sorted(table["seed"].unique()) == [1, 2]
    assert main(["study", "table", str(store.root), "-o", str(tmp_path / "t.xlsx")]) == 2
    assert "--output: must end in .parquet or .csv" in capsys.readouterr().err
    assert main(["study", "status", str(tmp_path)]) == 2
    assert "not a study store" in capsys.readouterr().err


def test_calibrate_writes_the_measured_samples(study_store, tmp_path, capsys):
    _, store = study_store
    out = tmp_path / "calibration.csv"
    assert main(["study", "calibrate", str(store.root), "-o", str(out)]) == 0
    table = pd.read_csv(out)
    assert len(table) == 2 and set(table["preset"]) == {"fast"} and (table["W"] == 8).all()
    assert (table["cpu_seconds"] > 0).all() and table["load"].notna().all()
    assert "triangular 2D fast: not measured" in capsys.readouterr().err  # one size only
