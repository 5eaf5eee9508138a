"""One sample of a study as a task: what a Dask worker runs.

:func:`run_task` runs the sample's :class:`~lmpfiber.jobs.SampleJob` into its statepoint
folder, once: a finished record is skipped; otherwise the task claims the record
(:mod:`.claims`; a record claimed by a live process is left to it, ``busy``), runs the job
(which resumes from its journal after a kill) with BLAS limited to one thread, and on an
exception records the attempt in ``<stem>.failed.json`` (type, message, traceback, attempt,
host, process, time) and tries again up to ``retries`` times (the journal replays what was
done, so a deterministic failure fails again at once). The task returns an :class:`Outcome`;
it raises only for a fault of the study runner itself.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
import traceback
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from threadpoolctl import threadpool_limits

from ..io.atomic import write_text_atomic
from ..jobs import SampleJob
from ..records import record_exists
from .claims import STALE_AFTER, claim

#: Outcomes of a task.
STATUSES = ("done", "skipped", "failed", "busy")


@dataclass(frozen=True)
class Task:
    """One sample of a study: the ``job`` of ``seed`` in statepoint ``statepoint`` of the
    store at ``store`` (a path the worker sees), with ``retries`` extra attempts and the
    claims' ``stale_after`` (s)."""

    store: str
    statepoint: str
    seed: int
    job: SampleJob
    retries: int = 0
    stale_after: float = STALE_AFTER

    @property
    def folder(self) -> Path:
        return Path(self.store) / self.statepoint

    @property
    def key(self) -> str:
        """A name of the task, unique within a store."""
        return f"sample-{self.statepoint}-{self.seed}"


@dataclass(frozen=True)
class Outcome:
    """What a task did: ``status`` (:data:`STATUSES`), ``message`` (the error of a failed
    sample, the claim's owner of a busy one), ``attempts`` made, wall and CPU ``seconds``,
    ``cpu_seconds`` of the task, the ``host`` and process id ``pid`` that ran it."""

    statepoint: str
    seed: int
    status: str
    message: str = ""
    attempts: int = 0
    seconds: float = 0.0
    cpu_seconds: float = math.nan
    host: str = ""
    pid: int = 0


def failure_path(folder: Path, stem: str) -> Path:
    return folder / f"{stem}.failed.json"


def record_failure(task: Task, exc: BaseException, attempt_seconds: float) -> int:
    """Append an attempt that raised ``exc`` to the sample's ``<stem>.failed.json``; the
    attempt's number (counted over every run of the store)."""
    path = failure_path(task.folder, task.job.stem)
    try:
        attempts = json.loads(path.read_text())["attempts"]
    except (OSError, ValueError, KeyError):
        attempts = []
    entry = {"attempt": len(attempts) + 1, "type": type(exc).__name__, "message": str(exc),
             "traceback": "".join(traceback.format_exception(exc)),
             "host": socket.gethostname(), "pid": os.getpid(),
             "time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
             "cpu_seconds": attempt_seconds}
    text = {"statepoint": task.statepoint, "seed": task.seed, "stem": task.job.stem,
            "attempts": attempts + [entry]}
    task.folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(text, indent=1) + "\n")
    return entry["attempt"]


def _clear_leftovers(folder: Path, stem: str) -> None:
    """Remove temporary files a killed writer of ``stem`` left (the claim is held)."""
    for tmp in [*folder.glob(f".{stem}.*.tmp"), folder / f"{stem}.journal.tmp"]:
        tmp.unlink(missing_ok=True)


def _attempts(task: Task) -> tuple[str, str, int]:
    """Run the claimed sample, retrying; (status, message, attempts)."""
    made = 0
    for _ in range(task.retries + 1):
        made += 1
        c0 = time.process_time()
        try:
            task.job.write(task.folder)
        except Exception as exc:  # a failed sample is recorded, the study goes on
            number = record_failure(task, exc, time.process_time() - c0)
            message = f"{type(exc).__name__}: {exc} (attempt {number})"
            continue
        failure_path(task.folder, task.job.stem).unlink(missing_ok=True)
        return "done", "", made
    return "failed", message, made


def run_task(task: Task) -> Outcome:
    """Run one sample of a study into its store, once (module docstring)."""
    t0, c0 = time.perf_counter(), time.process_time()
    record = task.folder / f"{task.job.stem}.json"

    def outcome(status: str, message: str = "", attempts: int = 0) -> Outcome:
        return Outcome(task.statepoint, task.seed, status, message, attempts,
                       time.perf_counter() - t0, time.process_time() - c0,
                       socket.gethostname(), os.getpid())

    if record_exists(record):
        return outcome("skipped")
    task.folder.mkdir(parents=True, exist_ok=True)
    held, owner = claim(task.folder / f"{task.job.stem}.lock", task.stale_after)
    if held is None:
        return outcome("busy", f"claimed by {owner.host}:{owner.pid}" if owner else "claimed")
    with held, threadpool_limits(limits=1):
        if record_exists(record):  # finished by another run since the first look
            return outcome("skipped")
        _clear_leftovers(task.folder, task.job.stem)
        return outcome(*_attempts(task))
