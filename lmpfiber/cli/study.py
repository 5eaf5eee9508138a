"""``lmpfiber study``: plan, run, inspect and read an ensemble study (``docs/studies.md``).

``plan`` (statepoints, samples, projected CPU and wall time), ``run`` (on a LocalCluster or a
Dask scheduler, into a resumable store), ``status`` (done, failed, running, missing per
statepoint), ``table`` (the tidy table of the records) and ``calibrate`` (the cost model's
calibration table from stores).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from ..errors import ParameterError
from ..io.atomic import atomic_path
from ..records import load_records
from ..studies import (CostModel, Store, StudyProgress, dask_client, load_study, makespan,
                       pending, run_study, worker_threads, write_calibration)
from ..studies.claims import STALE_AFTER
from ..studies.cost import dimension
from .options import number


def _duration(seconds: float) -> str:
    """``seconds`` as s, min, h or d (``?`` if unknown)."""
    if not math.isfinite(seconds):
        return "?"
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.1f} s"


def _store(args: argparse.Namespace, study) -> Store:
    """The store of ``-o``, default ``runs/<study name>``."""
    return Store(args.output if args.output is not None else Path("runs") / study.name)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help="ensemble studies: plan, run on Dask, status, table")
    commands = p.add_subparsers(dest="study_command", required=True,
                                parser_class=type(p))
    plan = commands.add_parser("plan", help="statepoints, samples, projected CPU and wall time")
    plan.add_argument("study", type=Path, help="study file (TOML)")
    plan.add_argument("-o", "--output", type=Path, help="store (default runs/<study name>)")
    plan.add_argument("--workers", type=number("--workers", int), default=os.cpu_count(),
                      help="workers of the projected wall time (default: the cores)")
    plan.set_defaults(func=run_plan)
    _register_run(commands)
    status = commands.add_parser("status", help="done, failed, running and missing samples "
                                                "per statepoint")
    status.add_argument("store", type=Path, help="store, or a study file (its default store)")
    status.set_defaults(func=run_status)
    table = commands.add_parser("table", help="the tidy table of a store's records")
    table.add_argument("store", type=Path, help="store (or folder of records)")
    table.add_argument("-o", "--output", type=Path, required=True,
                       help="table file: .parquet or .csv")
    table.add_argument("--columns", help="comma-separated columns (default all)")
    table.set_defaults(func=run_table)
    calib = commands.add_parser("calibrate", help="calibration table of the cost model from "
                                                  "the finished records of stores")
    calib.add_argument("stores", type=Path, nargs="+", help="stores")
    calib.add_argument("-o", "--output", type=Path, required=True, help="CSV file")
    calib.set_defaults(func=run_calibrate)


def _register_run(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("run", help="run a study's missing samples on Dask into its store")
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("-o", "--output", type=Path, help="store (default runs/<study name>)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=number("--workers", int), default=None,
                       help="LocalCluster worker processes (default: one per core)")
    where.add_argument("--scheduler", help="a running Dask scheduler: tcp://host:8786 or a "
                                           "scheduler file")
    p.add_argument("--threads-per-worker", type=number("--threads-per-worker", int),
                   default=1, help="tasks at once per LocalCluster worker (default 1)")
    p.add_argument("--retries", type=number("--retries", int, False), default=0,
                   help="extra attempts of a sample that raises (default 0)")
    p.add_argument("--retry-failed", action="store_true",
                   help="run again the samples whose failure is recorded")
    p.add_argument("--stale-after", type=number("--stale-after"), default=STALE_AFTER,
                   help="seconds without heartbeat after which another host's claim is stale "
                        f"(default {STALE_AFTER:g})")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run_run)


def _law_text(law) -> str:
    if law is None:
        return "not measured"
    return (f"{law.prefactor:.3g} N^{law.exponent:.2f}(±{law.exponent_err:.2f}) s (N = W^dim), "
            f"{law.n} samples at {law.sizes} sizes ({law.source})")


def _groups(keys) -> list[tuple]:
    """(model, dim, preset, bending) groups, sorted."""
    return sorted({(m, int(d), p, bool(b)) for m, d, p, b in keys})


def _group_name(key: tuple) -> str:
    model, dim, preset, bending = key
    return f"{model} {dim}D {preset}{' bending' if bending else ''}"


def run_plan(args: argparse.Namespace) -> None:
    study = load_study(args.study)
    store = _store(args, study)
    costs = CostModel.for_store(store if store.statepoint_ids() else None)
    print(f"study {study.name}: {len(study.samples)} statepoints, {study.n_samples} samples; "
          f"store {store.root}")
    print(f"{'statepoint':16}  {'':44} {'seeds':>5} {'done':>5} {'cpu/sample':>10} "
          f"{'cpu to run':>10}")
    todo = []
    for sp, seeds in study.samples:
        done = sum(s.done for s in store.samples(sp, seeds))
        cost = costs.predict(sp)
        todo += [cost] * (len(seeds) - done)
        print(f"{sp.id:16}  {sp.label:44} {len(seeds):5d} {done:5d} {_duration(cost):>10} "
              f"{_duration(cost * (len(seeds) - done)):>10}")
    for key in _groups((sp.model, dimension(sp), sp.preset, sp.kappa > 0)
                       for sp in study.statepoints):
        print(f"cost {_group_name(key)}: {_law_text(costs.law(*key))}")
    known = [c for c in todo if math.isfinite(c)]
    unknown = f" ({len(todo) - len(known)} of unknown cost)" if len(known) < len(todo) else ""
    cost = (f"{_duration(sum(known))} CPU; wall on {args.workers} workers, longest first: "
            f"{_duration(makespan(known, args.workers))}" if known or not todo
            else "cost not measured")
    print(f"to run: {len(todo)} samples{unknown}, {cost}")


def run_run(args: argparse.Namespace) -> None:
    study = load_study(args.study)
    store = _store(args, study)
    store.prepare(study)
    costs = CostModel.for_store(store)
    tasks, left = pending(study, store, costs, retries=args.retries,
                          retry_failed=args.retry_failed, stale_after=args.stale_after)
    print(f"study {study.name}: {study.n_samples} samples, {left['done']} done, "
          f"{left['failed']} failed before (--retry-failed to rerun), {len(tasks)} to run; "
          f"store {store.root}", file=sys.stderr)
    if not tasks:
        return
    try:
        with dask_client(args.workers, args.scheduler, args.threads_per_worker) as client:
            slots = worker_threads(client)
            predicted = [c for _, c in tasks]
            known = [c for c in predicted if math.isfinite(c)]
            cost = (f"predicted {_duration(sum(known))} CPU, wall "
                    f"{_duration(makespan(known, slots))}" if known else "cost not measured")
            print(f"{slots} task slots; {cost}", file=sys.stderr)
            progress = StudyProgress(study.name, predicted, args.quiet)
            try:
                outcomes = run_study(client, tasks, progress)
            finally:
                progress.close()
    except KeyboardInterrupt:
        raise ParameterError("study run", "interrupted; rerun the same command to resume "
                                          "(finished records are kept, journals resume)"
                             ) from None
    _summary(store, outcomes)


def _summary(store: Store, outcomes) -> None:
    counts = {s: sum(o.status == s for o in outcomes) for s in ("done", "skipped", "failed",
                                                                 "busy")}
    print(f"{counts['done']} done, {counts['skipped']} finished elsewhere, {counts['failed']} "
          f"failed, {counts['busy']} held by another run", file=sys.stderr)
    for o in outcomes:
        if o.status in ("failed", "busy"):
            print(f"  {o.statepoint} seed {o.seed}: {o.status}: {o.message}", file=sys.stderr)
    if counts["failed"]:
        print(f"lmpfiber study status {store.root}: the failures; --retry-failed runs them "
              "again", file=sys.stderr)


def run_status(args: argparse.Namespace) -> None:
    path = args.store
    store = (Store(Path("runs") / load_study(path).name) if path.is_file() else Store(path))
    store.check()
    rows, failures, totals = [], [], [0, 0, 0, 0]
    ordered = sorted(store.expected().items(), key=lambda item: (
        item[1][0].model, sorted(item[1][0].options.items()), item[1][0].z or 0.0,
        item[1][0].kappa, item[1][0].W))
    for sp_id, (sp, seeds) in ordered:
        states = store.samples(sp, seeds)
        done = sum(s.done for s in states)
        failed = [s for s in states if not s.done and s.failure is not None]
        running = sum(not s.done and s.running is not None for s in states)
        counts = [done, len(failed), running, len(states) - done - len(failed) - running]
        totals = [a + b for a, b in zip(totals, counts)]
        rows.append(f"{sp_id:16}  {sp.label:40} " + " ".join(f"{c:7d}" for c in counts))
        failures += [f"  {sp_id} seed {s.seed}: {s.failure['type']}: {s.failure['message']} "
                     f"(attempt {s.failure['attempt']}, {s.failure['host']})" for s in failed]
    print(f"store {store.root}: {len(rows)} statepoints, {sum(totals)} samples: "
          f"{totals[0]} done, {totals[1]} failed, {totals[2]} running, {totals[3]} missing")
    print(f"{'statepoint':16}  {'':40} {'done':>7} {'failed':>7} {'running':>7} "
          f"{'missing':>7}")
    print("\n".join(rows))
    if failures:
        print("failed:\n" + "\n".join(failures))


def run_table(args: argparse.Namespace) -> None:
    suffix = args.output.suffix.lower()
    if suffix not in (".parquet", ".csv"):
        raise ParameterError("--output", f"must end in .parquet or .csv, got {args.output}")
    columns = [c.strip() for c in args.columns.split(",")] if args.columns else None
    table = load_records(args.store, columns=columns)
    if table.empty:
        raise ParameterError("store", f"no finished record in {args.store}")
    with atomic_path(args.output) as tmp:
        table.to_parquet(tmp, index=False) if suffix == ".parquet" else table.to_csv(
            tmp, index=False)
    samples = table.groupby(["statepoint", "seed"], dropna=False).ngroups if {
        "statepoint", "seed"} <= set(table.columns) else "?"
    print(f"{args.output}: {len(table)} rows, {samples} samples, {table.shape[1]} columns",
          file=sys.stderr)


def run_calibrate(args: argparse.Namespace) -> None:
    stores = [Store(s) for s in args.stores]
    for store in stores:
        store.check()
    table = write_calibration(stores, args.output)
    costs = CostModel(table.iloc[:0], table)
    print(f"{args.output}: {len(table)} samples", file=sys.stderr)
    for key in _groups(table[["model", "dim", "preset", "bending"]].itertuples(index=False)):
        print(f"  {_group_name(key)}: {_law_text(costs.law(*key))}", file=sys.stderr)
