"""Running a study on Dask: the cluster, the tasks still to do, longest first, and the results.

:func:`dask_client` connects to a running scheduler (``tcp://host:8786`` or a scheduler file,
e.g. of ``dask scheduler --scheduler-file`` or a ``dask_jobqueue`` cluster) or starts a
``distributed.LocalCluster`` with one single-threaded worker process per core (Dask's nanny
sets ``OMP_NUM_THREADS`` = ``MKL_NUM_THREADS`` = ``OPENBLAS_NUM_THREADS`` = 1 in its workers,
and every task runs inside ``threadpoolctl.threadpool_limits(1)``). A LocalCluster's workers
exit with the process that started them, killed or not. :func:`pending` lists the samples
without a finished record (and, unless asked, without a recorded failure), largest predicted
cost first; :func:`run_study` submits them with that priority, so that the last task to start
is a small one, and collects their :class:`~lmpfiber.studies.task.Outcome` as they finish,
refreshing the statepoints' catalogs (:func:`lmpfiber.records.refresh`) on the way and at the
end. A task lost with its worker is rescheduled by Dask; one that Dask gives up on
(``KilledWorker``) is recorded as a failed attempt.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
import uuid
from pathlib import Path
from typing import Callable, Iterator

from ..errors import ParameterError
from ..records import refresh
from .claims import STALE_AFTER
from .cost import CostModel
from .spec import Study
from .store import Store
from .task import Outcome, Task, record_failure, run_task

#: Seconds between catalog refreshes while a study runs.
REFRESH_EVERY = 300.0


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None,
                threads_per_worker: int = 1) -> Iterator:
    """A ``distributed.Client`` (module docstring): of ``scheduler`` (an address or a
    scheduler file), else of a new LocalCluster of ``workers`` processes (default: one per
    core) with ``threads_per_worker`` threads each."""
    from distributed import Client, LocalCluster
    if scheduler is not None:
        if workers is not None:
            raise ParameterError("workers", "give --workers or --scheduler, not both: the "
                                            "workers of a scheduler are its own")
        where = ({"scheduler_file": scheduler} if Path(scheduler).is_file()
                 else {"address": scheduler})
        try:
            client = Client(**where, timeout="30s")
        except (OSError, TimeoutError) as exc:
            raise ParameterError("scheduler", f"cannot reach {scheduler}: {exc}") from None
        with client:
            yield client
        return
    n = (os.cpu_count() or 1) if workers is None else workers
    if n < 1 or threads_per_worker < 1:
        raise ParameterError("workers", f"needs >= 1 worker of >= 1 thread, got {n} x "
                                        f"{threads_per_worker}")
    with LocalCluster(n_workers=n, threads_per_worker=threads_per_worker, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def worker_threads(client) -> int:
    """Task slots of the client's cluster (workers x threads)."""
    return sum(w["nthreads"] for w in client.scheduler_info()["workers"].values())


def pending(study: Study, store: Store, costs: CostModel, *, retries: int = 0,
            retry_failed: bool = False, stale_after: float = STALE_AFTER
            ) -> tuple[list[tuple[Task, float]], dict[str, int]]:
    """The study's samples still to run, as (task, predicted CPU s), largest first, and the
    counts of those left alone: ``done`` (a finished record) and ``failed`` (a recorded
    failure, unless ``retry_failed``)."""
    root = str(store.root.resolve())
    todo, left = [], {"done": 0, "failed": 0}
    for sp, seeds in study.samples:
        cost = costs.predict(sp)
        for state in store.samples(sp, seeds, stale_after):
            if state.done or (state.failure is not None and not retry_failed):
                left["done" if state.done else "failed"] += 1
                continue
            task = Task(root, sp.id, state.seed, sp.job(state.seed), retries, stale_after)
            todo.append((task, cost))
    todo.sort(key=lambda tc: (tc[1] if math.isfinite(tc[1]) else -1.0, tc[0].job.params["W"]),
              reverse=True)
    return todo, left


def _lost(task: Task, exc: BaseException) -> Outcome:
    """The outcome of a task whose future raised (its worker died too often, the scheduler
    went away), recorded as a failed attempt."""
    number = record_failure(task, exc, math.nan)
    return Outcome(task.statepoint, task.seed, "failed",
                   f"{type(exc).__name__}: {exc} (attempt {number})", 1)


def run_study(client, tasks: list[tuple[Task, float]],
              on_outcome: Callable[[Outcome, float], None] | None = None,
              refresh_every: float = REFRESH_EVERY) -> list[Outcome]:
    """Run ``tasks`` (from :func:`pending`) on ``client``'s cluster, in that order of
    priority; their outcomes, as they finished (``on_outcome(outcome, predicted cost)``
    after each)."""
    from distributed import as_completed
    token = uuid.uuid4().hex[:8]
    futures = {}
    for rank, (task, cost) in enumerate(tasks):
        future = client.submit(run_task, task, key=f"{task.key}-{token}",
                               priority=len(tasks) - rank, pure=False)
        futures[future] = (task, cost)
    outcomes, dirty, last = [], set(), time.monotonic()
    for future in as_completed(futures):
        task, cost = futures[future]
        try:
            outcome = future.result()
        except Exception as exc:  # the task never returned: KilledWorker, lost scheduler
            outcome = _lost(task, exc)
        outcomes.append(outcome)
        dirty.add(task.folder)
        if on_outcome is not None:
            on_outcome(outcome, cost)
        if time.monotonic() - last > refresh_every:
            for folder in dirty:
                refresh(folder)
            dirty, last = set(), time.monotonic()
    for folder in dirty:
        refresh(folder)
    return outcomes
