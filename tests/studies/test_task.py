"""One sample as a task: done once, skipped after, left to a live claim, failures recorded."""

from __future__ import annotations

import json

import pytest
from study_files import TINY, same_table

from lmpfiber.records import read_record
from lmpfiber.studies import Statepoint, Store, Task, claim, run_task, study_from_dict

GOOD = Statepoint("triangular", 8, 3.3, {}, 0.0, 1.0, "fast", TINY, {}, (1, -1))
#: z above what pruning leaves of a W = 8 lattice (5.25): the generator refuses it.
IMPOSSIBLE = Statepoint("triangular", 8, 5.5, {}, 0.0, 1.0, "fast", TINY, {}, (1, -1))


def _task(tmp_path, sp: Statepoint, seed: int, retries: int = 0) -> Task:
    return Task(str(tmp_path), sp.id, seed, sp.job(seed), retries)


def test_a_task_runs_its_sample_once(tmp_path):
    task = _task(tmp_path, GOOD, 2)
    out = run_task(task)
    assert (out.status, out.attempts, out.message) == ("done", 1, "")
    assert out.cpu_seconds > 0 and out.pid > 0
    folder = tmp_path / GOOD.id
    record = read_record(folder / "triangular_W8_z3.3_seed2.json")
    same_table(record.table, GOOD.job(2).run().table)
    assert record.metadata["provenance"]["iterations"] == record.table["iterations"].sum()
    assert sorted(p.suffix for p in folder.iterdir()) == [".json", ".parquet"]
    mtime = (folder / "triangular_W8_z3.3_seed2.json").stat().st_mtime_ns
    assert run_task(task).status == "skipped"
    assert (folder / "triangular_W8_z3.3_seed2.json").stat().st_mtime_ns == mtime


def test_a_record_claimed_by_a_live_process_is_left_to_it(tmp_path):
    task = _task(tmp_path, GOOD, 3)
    task.folder.mkdir()
    held, _ = claim(task.folder / f"{task.job.stem}.lock")
    with held:
        out = run_task(task)
    assert out.status == "busy" and out.message.startswith("claimed by ")
    assert not any(task.folder.glob("*.json"))


def test_a_sample_that_raises_is_recorded_with_every_attempt(tmp_path):
    task = _task(tmp_path, IMPOSSIBLE, 1, retries=1)
    out = run_task(task)
    assert out.status == "failed" and out.attempts == 2
    assert out.message.startswith("ParameterError: z: target connectivity must be in (2, 5.25]")
    assert out.message.endswith("(attempt 2)")
    failed = json.loads((task.folder / "triangular_W8_z5.5_seed1.failed.json").read_text())
    assert [a["attempt"] for a in failed["attempts"]] == [1, 2]
    last = failed["attempts"][-1]
    assert last["type"] == "ParameterError" and "5.25" in last["message"]
    assert "Traceback" in last["traceback"] and "dilute" in last["traceback"]
    assert not (task.folder / "triangular_W8_z5.5_seed1.lock").exists()
    store = Store(tmp_path)
    (state,) = store.samples(IMPOSSIBLE, [1])
    assert not state.done and state.failure["attempt"] == 2 and state.running is None
    assert run_task(task).attempts == 2  # a new run counts on: attempts 3 and 4
    failed = json.loads((task.folder / "triangular_W8_z5.5_seed1.failed.json").read_text())
    assert len(failed["attempts"]) == 4


def test_store_prepares_and_refuses_a_statepoint_run_with_other_settings(tmp_path):
    study = study_from_dict({"name": "s", "preset": "fast", "seeds": 2, "protocol": TINY,
                             "models": [{"model": "triangular", "W": 8, "z": 3.3}]})
    store = Store(tmp_path / "store")
    store.prepare(study)
    store.prepare(study)  # again: the same settings
    sp = study.statepoints[0]
    path = store.folder(sp) / "statepoint.json"
    entry = json.loads(path.read_text())
    assert entry["id"] == sp.id and entry["settings"]["protocol"]["bisections"] == 6
    assert store.statepoint_ids() == [sp.id] and store.statepoint(sp.id) == sp
    assert [s.name for s in store.studies()] == ["s"]
    assert store.expected()[sp.id][1] == [1, 2]
    entry["settings"]["protocol"]["threshold"] = 1e-7  # as if the preset had changed
    del entry["settings"]["protocol"]["search"]  # a field an older lmpfiber did not have
    path.write_text(json.dumps(entry))
    with pytest.raises(Exception, match=r"other settings: protocol.threshold: 1e-07 in the "
                                        r"store, 1e-09 now"):
        store.prepare(study)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("x")
    with pytest.raises(Exception, match="not a study store"):
        Store(tmp_path / "other").prepare(study)
