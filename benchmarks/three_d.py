"""What a 3D packing-derived sample costs: generation and relaxation CPU seconds, their split.

    python benchmarks/three_d.py [--W 10 14 20] [--seeds 1 2 3] [--z 3.3] [--critical]
        [--data FILE ...] [--cache benchmarks/results/three_d.json]

For each size and seed: ``lmpfiber.models.generate("packing", dim=3, ...)`` (its CPU seconds),
then the paper preset's full sample (``run_sample``, both directions) or with ``--critical``
only gamma_c(+) and K_c (``critical_strain``, as ``lmpfiber critical``). ``--data`` runs the
given data files instead of generating (the fixed benchmark network
``shared/data/packing3d_W20_z3.3_seed1.data``). CPU seconds of the process
(``time.process_time``, LAMMPS in-process on one rank), split into the Newton attempts'
factorizations, the rest of the Newton attempts (Hessians, solves, energy evaluations) and
everything else (FIRE runs, LAMMPS re-evaluations, the protocol), with the counts of
:func:`lmpfiber.solvers.tally.tally`. Rows are cached in the JSON file by their key (a rerun
redoes only missing rows) and written to ``three_d.md`` beside it with the cost exponent of
CPU against the number of nodes (least squares in log-log over the generated rows).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from scipy import stats

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.io import read_data
from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import generate
from lmpfiber.protocol import critical_strain, preset, run_sample
from lmpfiber.provenance import code_digest
from lmpfiber.solvers.tally import tally

COLUMNS = ("network", "nodes", "bonds", "generation s", "run", "CPU s", "factorization s",
           "Newton rest s", "FIRE and rest s", "factorizations", "Newton iterations",
           "factorizations / iteration", "gamma_c (+ / -)", "K_c (+ / -)", "load", "code")


def relax(net, critical: bool) -> dict:
    """CPU split, counts and results of the paper preset's relaxation of ``net``."""
    chosen = preset("paper")
    before, start = tally().snapshot(), time.process_time()
    with LammpsShear(net, minimizer=chosen.minimizer) as sim:
        if critical:
            found = {1: critical_strain(sim, chosen.protocol, direction=1)}
        else:
            found = run_sample(sim, chosen.protocol).critical
    cpu = time.process_time() - start
    spent = {k: v - before[k] for k, v in tally().snapshot().items()}
    return {"run": "critical (+)" if critical else "sample (+, -)", "CPU s": cpu,
            "factorization s": spent["factor_seconds"],
            "Newton rest s": spent["newton_seconds"] - spent["factor_seconds"],
            "FIRE and rest s": cpu - spent["newton_seconds"],
            "factorizations": spent["factorizations"],
            "Newton iterations": spent["newton_iterations"],
            "factorizations / iteration": spent["factorizations"]
            / max(spent["newton_iterations"], 1),
            "gamma_c (+ / -)": " / ".join(f"{c.gamma_c:.10f}" for c in found.values()),
            "K_c (+ / -)": " / ".join(f"{c.K_c:.6g}" for c in found.values())}


def row(source: str, W: int | None, seed: int | None, z: float, critical: bool) -> dict:
    """One table row: a data file (``source``) or a network generated for (W, seed)."""
    start = time.process_time()
    if W is None:
        net, generation, name = read_data(source, dim=3), float("nan"), Path(source).name
    else:
        net = generate("packing", W=W, seed=seed, dim=3, z=z)
        generation, name = time.process_time() - start, f"W={W} seed {seed}"
    return {"network": name, "nodes": net.n_nodes, "bonds": net.n_bonds,
            "generation s": generation, **relax(net, critical),
            "load": os.getloadavg()[0], "code": code_digest()[:12]}


def table(rows: dict, z: float) -> str:
    """Markdown table of the cached rows and the cost exponent of their CPU in N."""
    lines = [f"3D jammed-packing networks, z = {z}; paper preset; CPU = process time on a "
             "shared 2-core machine (load: 1-minute load average at the row's end).", "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows.values():
        lines.append("| " + " | ".join(f"{r[c]:.3g}" if isinstance(r[c], float) else str(r[c])
                                       for c in COLUMNS) + " |")
    for run in sorted({r["run"] for r in rows.values()}):
        fit = [(r["nodes"], r["CPU s"]) for r in rows.values()
               if r["run"] == run and not np.isnan(r["generation s"])]
        if len({n for n, _ in fit}) >= 2:
            n, cpu = np.log(np.array(fit)).T
            lines += ["", f"{run}: CPU ~ N^{stats.linregress(n, cpu).slope:.2f} "
                          f"({len(fit)} rows)"]
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--W", type=int, nargs="+", default=[10, 14, 20])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--z", type=float, default=3.3)
    p.add_argument("--critical", action="store_true", help="gamma_c(+) and K_c only")
    p.add_argument("--data", nargs="*", default=[], help="data files instead of generating")
    p.add_argument("--cache", type=Path,
                   default=Path(__file__).parent / "results" / "three_d.json")
    a = p.parse_args()
    rows = json.loads(a.cache.read_text()) if a.cache.exists() else {}
    jobs = ([(d, None, None) for d in a.data] if a.data
            else [(None, W, s) for W in a.W for s in a.seeds])
    for source, W, seed in jobs:
        key = f"{source or f'W{W}-s{seed}-z{a.z}'}:{'critical' if a.critical else 'sample'}"
        if key not in rows:
            rows[key] = row(source, W, seed, a.z, a.critical)
            write_text_atomic(a.cache, json.dumps(rows, indent=1))
            write_text_atomic(a.cache.with_suffix(".md"), table(rows, a.z))
            print(json.dumps(rows[key]), flush=True)


if __name__ == "__main__":
    main()
