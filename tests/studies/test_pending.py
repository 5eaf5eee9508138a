"""The tasks of a run: what is left, largest predicted cost first; the progress counts."""

from __future__ import annotations

import pandas as pd
import pytest
from study_files import TINY

from lmpfiber.records import write_record
from lmpfiber.studies import (CostModel, Outcome, Store, StudyProgress, pending,
                              study_from_dict)
from lmpfiber.studies.cost import COLUMNS
from lmpfiber.studies.task import record_failure


def _study():
    return study_from_dict({"name": "p", "preset": "fast", "seeds": 2, "protocol": TINY,
                            "models": [{"model": "triangular", "W": [8, 16, 12], "z": 3.3},
                                       {"model": "voronoi", "W": 40, "z": 2.6}]})


def test_largest_predicted_cost_first_and_done_or_failed_left_alone(tmp_path):
    study = _study()
    store = Store(tmp_path / "store")
    store.prepare(study)
    calibration = pd.DataFrame(
        [{"model": "triangular", "preset": "fast", "bending": False, "W": W, "seed": 1,
          "dim": 2, "n_nodes": W * W, "cpu_seconds": 1e-3 * W ** 3, "host": "h", "load": 0.0,
          "code": "c"} for W in (8, 16)], columns=list(COLUMNS))
    costs = CostModel(calibration.iloc[:0], calibration)
    tasks, left = pending(study, store, costs)
    order = [(t.job.model, t.job.params["W"]) for t, _ in tasks]
    # triangular costs 1e-3 W^3 s; voronoi (not measured: the pooled fit of the preset, which
    # is the triangular one) at W = 40 first
    assert order == [("voronoi", 40)] * 2 + [("triangular", W) for W in (16, 16, 12, 12, 8, 8)]
    assert tasks[2][1] == pytest.approx(1e-3 * 16 ** 3, rel=1e-9)
    assert left == {"done": 0, "failed": 0}
    small = study.statepoints[0]
    write_record(store.folder(small) / f"{small.job(1).stem}.json", pd.DataFrame({"a": [1]}),
                 {})
    record_failure(next(t for t, _ in tasks if t.job.stem == small.job(2).stem),
                   ValueError("boom"), 1.0)
    tasks, left = pending(study, store, costs)
    assert left == {"done": 1, "failed": 1} and len(tasks) == 6
    tasks, left = pending(study, store, costs, retry_failed=True, retries=3)
    assert left == {"done": 1, "failed": 0} and len(tasks) == 7
    assert {t.retries for t, _ in tasks} == {3}


def test_unknown_costs_order_by_size():
    study = _study()
    tasks, _ = pending(study, Store("/nonexistent/store"), CostModel(
        pd.DataFrame(columns=list(COLUMNS)), pd.DataFrame(columns=list(COLUMNS))))
    assert [t.job.params["W"] for t, _ in tasks] == [40, 40, 16, 16, 12, 12, 8, 8]


def test_progress_counts_samples_and_weighs_them_by_cost():
    progress = StudyProgress("s", [10.0, float("nan"), 2.0], quiet=True)
    assert progress.bar.total == 10.0 + 6.0 + 2.0  # an unknown cost counts as the mean
    progress(Outcome("a", 1, "done"), 10.0)
    progress(Outcome("a", 2, "failed"), float("nan"))
    assert progress.spent == 16.0 and progress.left == 1
    assert progress.counts == {"done": 1, "failed": 1}
    progress.close()
