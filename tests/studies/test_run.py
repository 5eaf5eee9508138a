"""Studies on Dask: a real scheduler and workers, a killed run resumed, a failing sample.

Each test runs W = 8-10 samples of about a second of CPU (:mod:`study_files`)."""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from study_files import same_table, write_study

from lmpfiber.cli import main
from lmpfiber.records import finished_records, load_records, read_record
from lmpfiber.studies import load_study

BIN = Path(sys.executable).parent
MODELS = [{"model": "triangular", "W": [8, 10], "z": 3.3}]


def _wait(condition, timeout: float, what: str) -> None:
    deadline = time.time() + timeout
    while not condition():
        if time.time() > deadline:
            raise TimeoutError(what)
        time.sleep(0.1)


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A ``dask scheduler`` and two ``dask worker`` processes on localhost, random ports;
    the scheduler's address."""
    folder = tmp_path_factory.mktemp("dask")
    file = folder / "scheduler.json"
    common = ["--no-dashboard"]
    procs = [subprocess.Popen([BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--scheduler-file", file, *common], cwd=folder,
                              stderr=subprocess.DEVNULL)]
    try:
        _wait(file.is_file, 120, "the scheduler's file")
        procs += [subprocess.Popen([BIN / "dask", "worker", "--scheduler-file", file,
                                    "--nthreads", "1", "--nworkers", "1", "--name", f"w{i}",
                                    *common], cwd=folder, stderr=subprocess.DEVNULL)
                  for i in range(2)]
        from distributed import Client
        with Client(scheduler_file=str(file), timeout="60s") as client:
            client.wait_for_workers(2, timeout=180)
            yield client.scheduler.address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=60)


def _records(store: Path) -> dict[str, Path]:
    """Every finished record of a store: stem -> JSON path."""
    return {stem: folder / f"{stem}.json" for folder in store.iterdir() if folder.is_dir()
            for stem in finished_records(folder)}


def test_a_study_on_a_dask_scheduler_equals_the_samples_run_serially(tmp_path, scheduler,
                                                                     capsys):
    study_file = write_study(tmp_path, "dask6", MODELS, seeds=3)
    store = tmp_path / "store"
    assert main(["study", "run", str(study_file), "-o", str(store), "--scheduler", scheduler,
                 "-q"]) == 0
    assert "6 done, 0 finished elsewhere, 0 failed" in capsys.readouterr().err
    records = _records(store)
    assert len(records) == 6
    hosts = set()
    for sp, seed in load_study(study_file).tasks():
        job = sp.job(seed)
        stored = read_record(records[job.stem])
        serial = job.run()
        same_table(stored.table, serial.table)
        for d in ("+1", "-1"):
            got, want = stored.metadata["critical"][d], serial.metadata["critical"][d]
            assert (got["gamma_c"], got["K_c"]) == (want["gamma_c"], want["K_c"])
        hosts.add(stored.metadata["provenance"]["pid"])
    assert len(hosts) == 2  # both workers ran samples
    table = load_records(store)
    assert table.groupby("statepoint")["seed"].nunique().to_list() == [3, 3]


def test_a_failing_sample_is_recorded_and_the_others_finish(tmp_path, scheduler, capsys):
    """z = 5.5 exceeds what pruning leaves of a W = 8 lattice: that sample fails, with the
    generator's message; the others finish; a rerun leaves it alone unless asked."""
    models = [{"model": "triangular", "W": 8, "z": 3.3},
              {"model": "triangular", "W": 8, "z": 5.5, "seeds": [1]}]
    study_file = write_study(tmp_path, "fails", models, seeds=[1, 2])
    store = tmp_path / "store"
    run = ["study", "run", str(study_file), "-o", str(store), "--scheduler", scheduler, "-q"]
    assert main(run) == 0
    err = capsys.readouterr().err
    assert "2 done, 0 finished elsewhere, 1 failed" in err
    assert "seed 1: failed: ParameterError: z: target connectivity must be in (2, 5.25]" in err
    assert "got 5.5 (attempt 1)" in err
    assert len(_records(store)) == 2
    assert main(["study", "status", str(store)]) == 0
    out = capsys.readouterr().out
    assert "3 samples: 2 done, 1 failed, 0 running, 0 missing" in out
    assert "seed 1: ParameterError: z: target connectivity must be in (2, 5.25]" in out
    assert "(attempt 1," in out
    assert main(run) == 0
    assert "2 done, 1 failed before (--retry-failed to rerun), 0 to run" in \
        capsys.readouterr().err
    assert main(run + ["--retry-failed"]) == 0
    assert "(attempt 2)" in capsys.readouterr().err


def test_a_killed_worker_s_sample_is_rescheduled_and_resumed(tmp_path, scheduler):
    """SIGKILL the worker process running a sample (the pid in its claim) once its journal
    holds states: Dask reschedules the task, the next worker takes the stale claim over and
    resumes the journal; the record is written by another process and equals the sample run
    serially."""
    study_file = write_study(tmp_path, "worker", [{"model": "triangular", "W": 12, "z": 3.3}],
                             seeds=[1, 2], protocol={})
    store = tmp_path / "store"
    command = [BIN / "lmpfiber", "study", "run", study_file, "-o", store, "--scheduler",
               scheduler, "-q"]
    proc = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    journals = lambda: [j for j in store.rglob("*.journal") if j.stat().st_size > 4096]
    _wait(lambda: store.is_dir() and bool(journals()), 300, "a journal with states")
    journal = journals()[0]
    lock = journal.with_suffix(".lock")
    killed = json.loads(lock.read_text())["pid"]
    os.kill(killed, signal.SIGKILL)
    err = proc.communicate(timeout=600)[1]
    assert proc.returncode == 0, err
    assert "2 done, 0 finished elsewhere, 0 failed" in err
    record = read_record(journal.with_suffix(".json"))
    assert record.metadata["provenance"]["pid"] != killed
    sp, seed = next((sp, seed) for sp, seed in load_study(study_file).tasks()
                    if sp.job(seed).stem == journal.stem)
    same_table(record.table, sp.job(seed).run().table)


def _snapshot(records: dict[str, Path]) -> dict[str, tuple]:
    """mtime and SHA-256 of each record's JSON and table."""
    out = {}
    for stem, path in records.items():
        table = path.with_name(json.loads(path.read_text())["table"]["file"])
        out[stem] = tuple((p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
                          for p in (path, table))
    return out


def test_a_killed_study_resumes_with_every_sample_once(tmp_path):
    """SIGKILL ``study run`` once two records are finished; its LocalCluster worker dies
    with it; the rerun keeps the finished records untouched, finishes the others and leaves
    one record per sample and no lock, journal or temporary file."""
    study_file = write_study(tmp_path, "killed", MODELS, seeds=3)
    store = tmp_path / "store"
    command = [BIN / "lmpfiber", "study", "run", study_file, "-o", store, "--workers", "1",
               "-q"]
    proc = subprocess.Popen(command, stderr=subprocess.DEVNULL)
    try:
        _wait(lambda: len(_records(store)) >= 2 if store.is_dir() else False, 300,
              "two finished records")
        children = psutil.Process(proc.pid).children(recursive=True)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    _wait(lambda: not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE
                          for c in children), 60, "the workers to exit")
    before = _snapshot(_records(store))
    assert 2 <= len(before) < 6
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"{len(before)} done, 0 failed before" in done.stderr
    after = _records(store)
    assert len(after) == 6
    assert {s: v for s, v in _snapshot(after).items() if s in before} == before
    names = [p.name for p in store.rglob("*") if p.is_file()]
    assert sum(n.endswith(".parquet") and n != "catalog.parquet" for n in names) == 6
    assert not [n for n in names if n.endswith((".lock", ".journal", ".tmp", ".failed.json",
                                                ".break"))]
    for sp, seed in load_study(study_file).tasks():
        assert (store / sp.id / f"{sp.job(seed).stem}.json").is_file()


def test_two_runs_on_one_store_compute_each_record_once(tmp_path):
    """Two ``study run`` processes started together on one store: every sample is done by
    exactly one of them (their "done" counts add up to the samples), the other finds it
    claimed or finished."""
    study_file = write_study(tmp_path, "twice", [{"model": "triangular", "W": 8, "z": 3.3}],
                             seeds=4)
    store = tmp_path / "store"
    main(["study", "plan", str(study_file), "-o", str(store)])  # nothing written
    assert not store.exists()
    command = [BIN / "lmpfiber", "study", "run", study_file, "-o", store, "--workers", "1",
               "-q"]
    procs = [subprocess.Popen(command, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    errs = [p.communicate(timeout=600)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errs
    summaries = [re.search(r"^(\d+) done, \d+ finished elsewhere", e, re.M) for e in errs]
    done = [int(m.group(1)) if m else 0 for m in summaries]  # none: found all finished
    assert sum(done) == 4, errs
    assert len(_records(store)) == 4
