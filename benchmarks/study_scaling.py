"""Scaling of the study runner: 1 against 2 Dask workers, the overhead per task, load() time.

    python benchmarks/study_scaling.py [--W 20] [--samples 16] [--preset paper]
        [--workers 1 2] [--records 10000] [--quiet-load 0.5] [--out benchmarks/results]

Runs one study of ``--samples`` triangular networks (z = 3.3, the preset's protocol, both
directions) into a fresh store with each LocalCluster size of ``--workers`` (one
single-threaded worker process each) and times the run (cluster started: the wall time from
the first submission to the last result) and the cluster's start apart. The Dask overhead per
task is (workers x run wall - the tasks' own wall seconds) / tasks: the time a worker slot is
not inside a sample, scheduling, transfer and idling at the end included; the round trip of
an empty task on the same cluster is its floor. Then it writes ``--records`` synthetic records
(copies of the study's records, 100 per statepoint folder) and times
:func:`lmpfiber.records.load_records` on them cold (building every folder's catalog), warm
(reading the catalogs) and warm with six columns. ``--quiet-load`` waits until the 1-minute
load average is below it (up to an hour) before each timed run and records the load seen.
Writes ``study_scaling.md`` (the table) to ``--out``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

from lmpfiber import code_digest
from lmpfiber.records import finished_records, load_records, read_record, write_record
from lmpfiber.studies import (CostModel, Store, dask_client, pending, run_study,
                              study_from_dict, worker_threads)

RUNS = Path("runs/study_scaling")


def wait_quiet(limit: float | None) -> float:
    """Wait until the 1-minute load average is below ``limit`` (None: do not wait; at most
    an hour); the load average then."""
    deadline = time.time() + 3600
    while limit is not None and os.getloadavg()[0] >= limit and time.time() < deadline:
        time.sleep(30)
    return os.getloadavg()[0]


def noop(x: int) -> int:
    return x


def timed_run(study, workers: int, quiet: float | None) -> dict:
    """One study run on a fresh LocalCluster of ``workers``: its timings."""
    store = Store(RUNS / f"W{study.statepoints[0].W}-{workers}w")
    shutil.rmtree(store.root, ignore_errors=True)
    store.prepare(study)
    tasks, _ = pending(study, store, CostModel.for_store(None))
    load = wait_quiet(quiet)
    t0 = time.perf_counter()
    with dask_client(workers) as client:
        started = time.perf_counter() - t0
        t1 = time.perf_counter()
        outcomes = run_study(client, tasks)
        wall = time.perf_counter() - t1
        slots = worker_threads(client)
        t2 = time.perf_counter()
        client.gather(client.map(noop, range(200), pure=False))
        empty = (time.perf_counter() - t2) / 200 * slots
    inside = sum(o.seconds for o in outcomes)
    assert all(o.status == "done" for o in outcomes), [o.message for o in outcomes]
    return {"workers": workers, "samples": len(outcomes), "start": started, "wall": wall,
            "cpu": sum(o.cpu_seconds for o in outcomes),
            "overhead_ms": 1000 * (slots * wall - inside) / len(outcomes),
            "empty_ms": 1000 * empty, "load": load, "store": store}


def synthetic_store(source: Store, n: int, per_folder: int = 100) -> Path:
    """``n`` records copied from ``source``'s, ``per_folder`` to a statepoint folder."""
    root = RUNS / f"synthetic-{n}"
    shutil.rmtree(root, ignore_errors=True)
    originals = [read_record(folder / f"{stem}.json") for folder in
                 map(source.folder, source.statepoint_ids())
                 for stem in finished_records(folder)]
    for i in range(n):
        folder = root / f"{i // per_folder:016x}"
        if i % per_folder == 0:
            folder.mkdir(parents=True)
            (folder / "statepoint.json").write_text("{}\n")
        record = originals[i % len(originals)]
        meta = {**record.metadata, "network": {**record.metadata["network"], "seed": i}}
        write_record(folder / f"synthetic_seed{i}.json", record.table, meta)
    return root


def timed_loads(root: Path, quiet: float | None) -> dict:
    out = {"load": wait_quiet(quiet)}
    for name, kwargs in (("cold", {}), ("warm", {}),
                         ("warm6", {"columns": ["W", "seed", "direction", "excess", "K",
                                                "K_c"]})):
        t0 = time.perf_counter()
        table = load_records(root, **kwargs)
        out[name] = time.perf_counter() - t0
        out[f"{name}_rows"] = len(table)
    return out


def report(runs: list[dict], loads: dict, n: int, args) -> str:
    lines = [f"# Study runner scaling (`python benchmarks/study_scaling.py --W {args.W} "
             f"--samples {args.samples} --preset {args.preset} --records {n}`)", "",
             f"Code {code_digest()}; {os.cpu_count()} cores; LocalCluster of single-threaded "
             "worker processes; wall from the first submission to the last result.", "",
             "| workers | samples | cluster start (s) | run wall (s) | task CPU (s) | "
             "speed-up | overhead per task (ms) | empty task (ms) | load avg at start |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        lines.append(f"| {r['workers']} | {r['samples']} | {r['start']:.1f} | {r['wall']:.1f} "
                     f"| {r['cpu']:.1f} | {runs[0]['wall'] / r['wall']:.2f} "
                     f"| {r['overhead_ms']:.0f} | {r['empty_ms']:.1f} | {r['load']:.2f} |")
    lines += ["", f"`load_records` on {n} synthetic records ({loads['warm_rows']} rows; load "
                  f"average {loads['load']:.2f} at start):", "",
              "| read | seconds | rows |", "|---|---|---|",
              f"| cold: every folder's catalog built | {loads['cold']:.1f} | "
              f"{loads['cold_rows']} |",
              f"| warm: the catalogs | {loads['warm']:.2f} | {loads['warm_rows']} |",
              f"| warm, 6 columns | {loads['warm6']:.2f} | {loads['warm6_rows']} |", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--W", type=int, default=20)
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--preset", default="paper")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--records", type=int, default=10000)
    p.add_argument("--quiet-load", type=float, default=None)
    p.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    args = p.parse_args(argv)
    study = study_from_dict({"name": "scaling", "preset": args.preset, "seeds": args.samples,
                             "models": [{"model": "triangular", "W": args.W, "z": 3.3}]})
    runs = []
    for workers in args.workers:
        runs.append(timed_run(study, workers, args.quiet_load))
        print({k: v for k, v in runs[-1].items() if k != "store"}, file=sys.stderr)
    loads = timed_loads(synthetic_store(runs[0]["store"], args.records), args.quiet_load)
    print(loads, file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    text = report(runs, loads, args.records, args)
    (args.out / "study_scaling.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
