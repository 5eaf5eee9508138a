"""CPU cost of gamma_c: the paper's bisection against the fold search, W = 20 .. 100.

    python benchmarks/critical_speed.py run --method bisection --W 20 36 50 70 100 --seeds 1 2 3
    python benchmarks/critical_speed.py run --method fold --W 20 36 50 70 100 --seeds 1 2 3
    python benchmarks/critical_speed.py table      # writes benchmarks/results/critical_speed.md

``run`` does :func:`lmpfiber.protocol.critical_strain` (one direction: relax at gamma = 0,
bracket, find gamma_c, the two sweep points of K_c) with the ``paper`` preset, for every size,
seed and direction asked, each in a fresh LAMMPS engine, and writes one JSON file per run to
``--out`` (a run whose file exists is skipped, so a killed batch resumes). ``--method
bisection`` is the paper's protocol (``Protocol.paper()``); ``--method fold`` is
``Protocol(search="fold")`` (:mod:`lmpfiber.protocol.fold_search`). CPU is the process time of
the whole call (LAMMPS in-process, one MPI rank), with the load average at its start and end:
the machine is shared. A bisection run keeps its journal in ``--scratch``; the fold run of the
same sample reads the bisection's bracketing floppy state and its final floppy state from it
and runs the fold continuation from each, so that ``table`` can give |gamma_c(fold) -
gamma_c(bisection)| from the same floppy state.

``table`` collects the JSON files: per size the mean CPU per sample (both directions) of each
method, their ratio, the cost exponents in N (least squares of log CPU on log N) and the
gamma_c differences, and writes the markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import triangular
from lmpfiber.protocol import critical_strain, preset
from lmpfiber.provenance import code_digest

RESULTS = Path(__file__).parent / "results"
DEFAULT_OUT = RESULTS / "critical_speed"
DEFAULT_SCRATCH = Path("/tmp/lmpfiber-critical-speed")


def run_name(W: int, z: float, seed: int, direction: int, method: str) -> str:
    return f"W{W}_z{z:g}_seed{seed}_d{direction:+d}_{method}"


def commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(Path(__file__).parent), "rev-parse", "--short",
                               "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def bisection_run(W: int, z: float, seed: int, direction: int, scratch: Path) -> dict:
    """critical_strain with the paper preset, journaled to ``scratch`` (the fold run reads
    its floppy states from there)."""
    net = triangular(W=W, z=z, seed=seed)
    p = preset("paper")
    journal = scratch / (run_name(W, z, seed, direction, "bisection") + ".journal")
    journal.unlink(missing_ok=True)  # a fresh run: its CPU is this process's
    c0 = time.process_time()
    with LammpsShear(net, minimizer=p.minimizer) as engine:
        result = critical_strain(engine, p.protocol, direction=direction, journal=journal)
    cpu = time.process_time() - c0
    return {"cpu": cpu, "gamma_c": result.gamma_c, "gamma_lo": result.gamma_lo,
            "gamma_hi": result.gamma_hi, "K_c": result.K_c, "iterations": result.iterations,
            "cpu_phases": result.cpu_seconds, "journal": str(journal)}


def fold_run(W: int, z: float, seed: int, direction: int, scratch: Path) -> dict:
    from fold_benchmark import fold_critical  # the fold run, kept with this script
    return fold_critical(W, z, seed, direction, scratch)


def run(args: argparse.Namespace) -> None:
    args.out.mkdir(parents=True, exist_ok=True)
    args.scratch.mkdir(parents=True, exist_ok=True)
    for W in args.W:
        for seed in args.seeds:
            for direction in args.directions:
                path = args.out / (run_name(W, args.z, seed, direction, args.method) + ".json")
                if path.exists():
                    continue
                load0 = os.getloadavg()
                go = bisection_run if args.method == "bisection" else fold_run
                found = go(W, args.z, seed, direction, args.scratch)
                record = {"W": W, "z": args.z, "seed": seed, "direction": direction,
                          "method": args.method, **found, "load_start": load0,
                          "load_end": os.getloadavg(), "code": code_digest(),
                          "commit": commit(), "peak_rss_mb":
                              resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
                write_text_atomic(path, json.dumps(record, indent=1, default=float))
                print(f"W {W} seed {seed} {direction:+d} {args.method}: gamma_c "
                      f"{found['gamma_c']:.10f} K_c {found['K_c']:.5g} CPU {found['cpu']:.1f} s "
                      f"load {load0[0]:.1f}", flush=True)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run critical_strain and write one JSON per run")
    r.add_argument("--method", choices=("bisection", "fold"), required=True)
    r.add_argument("--W", type=int, nargs="+", default=[20, 36, 50, 70, 100])
    r.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    r.add_argument("--directions", type=int, nargs="+", choices=(1, -1), default=[1, -1])
    r.add_argument("--z", type=float, default=3.3)
    r.add_argument("--out", type=Path, default=DEFAULT_OUT)
    r.add_argument("--scratch", type=Path, default=DEFAULT_SCRATCH)
    t = sub.add_parser("table", help="write the markdown table from the JSON files")
    t.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    if args.command == "run":
        run(args)
    else:
        from fold_benchmark import write_table
        write_table(args.out, RESULTS / "critical_speed.md")


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    sys.exit(main())
