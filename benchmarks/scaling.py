"""Cost and memory of the shear protocol's parts against system size N (triangular z = 3.3).

W must be even (the periodic triangular lattice), so 36 stands for the 35 of issue 6.

    python benchmarks/scaling.py [--W 20 36 50 70 100 200] [--seed 1] [--rigid-max 100]
                                 [--steps-max 100]

Each size runs in its own process (so that its peak memory is its own) and measures, with the
default LAMMPS minimizer (FIRE, ftol 1e-12 on the force 2-norm):

* generation time of the diluted network;
* FIRE cost per iteration (ms): a fixed 2000-iteration FIRE run after a step to gamma = 0.05;
* floppy steps: gamma = 0.05 .. 0.15 in steps of 0.05 from the relaxed gamma = 0 state, mean
  wall time and FIRE iterations per step (far below gamma_c; only for W <= ``--steps-max``);
* the first rigid step: bracketing by dgamma = 0.01 up to the first state with
  |sigma_xy| >= 1e-9, its iterations, time and whether it converged within the 1e6-iteration
  cap (only for W <= ``--rigid-max``);
* peak resident memory of the process.

Prints a markdown table (one row as each size finishes) and fits the exponent of the
per-iteration cost and of the first-rigid-step iterations against N (nodes).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np


def measure(W: int, seed: int, steps: bool, rigid: bool) -> dict:
    """All measurements of one size (runs in the child process)."""
    from lmpfiber.models import triangular
    from lmpfiber.engines.lammps import LammpsShear, Minimizer

    t0 = time.perf_counter()
    net = triangular(W=W, z=3.3, seed=seed)
    row = {"W": W, "nodes": net.n_nodes, "bonds": net.n_bonds,
           "generate_s": time.perf_counter() - t0}
    with LammpsShear(net, minimizer=Minimizer(ftol=1e-30, maxiter=2000, polish=None)) as sim:
        t0 = time.perf_counter()
        step = sim.step_to(0.05)
        row["ms_per_iteration"] = 1e3 * (time.perf_counter() - t0) / step.iterations
    with LammpsShear(net) as sim:
        sim.relax()
        if not steps:
            row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            return row
        times, iters = [], []
        for gamma in (0.05, 0.10, 0.15):
            t0 = time.perf_counter()
            step = sim.step_to(gamma)
            times.append(time.perf_counter() - t0)
            iters.append(step.iterations)
        row["floppy_step_s"], row["floppy_step_iterations"] = float(np.mean(times)), float(np.mean(iters))
        if rigid:
            gamma = 0.15
            while True:
                gamma = round(gamma + 0.01, 10)
                t0 = time.perf_counter()
                step = sim.step_to(gamma)
                if abs(step.sigma("xy")) >= 1e-9:
                    row.update(first_rigid_gamma=gamma, first_rigid_s=time.perf_counter() - t0,
                               first_rigid_iterations=step.iterations,
                               first_rigid_converged=step.converged)
                    break
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def _fit(rows: list[dict], key: str) -> str:
    pts = [(r["nodes"], r[key]) for r in rows if r.get(key)]
    if len(pts) < 2:
        return "n/a"
    n, y = np.log(np.array(pts, dtype=float)).T
    return f"{np.polyfit(n, y, 1)[0]:.2f}"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, nargs="+", default=[20, 36, 50, 70, 100, 200])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rigid-max", type=int, default=100,
                    help="largest W whose first rigid step is measured")
    ap.add_argument("--steps-max", type=int, default=100,
                    help="largest W whose strain steps are measured")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child is not None:
        print(json.dumps(measure(args.child, args.seed, args.child <= args.steps_max,
                                 args.child <= args.rigid_max)))
        return
    print(f"triangular z = 3.3, seed {args.seed}, default Minimizer (FIRE, ftol 1e-12)\n")
    print("| W | nodes | bonds | generate (s) | FIRE ms/iteration | floppy step (s) | "
          "floppy step iterations | first rigid gamma | first rigid step (s) | "
          "first rigid iterations | peak RSS (MB) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|", flush=True)
    rows = []
    for W in args.W:
        out = subprocess.run([sys.executable, __file__, "--child", str(W), "--seed",
                              str(args.seed), "--rigid-max", str(args.rigid_max),
                              "--steps-max", str(args.steps_max)],
                             check=True, capture_output=True, text=True).stdout
        r = json.loads(out.strip().splitlines()[-1])
        rows.append(r)
        rigid = (f"{r['first_rigid_gamma']:.2f} | {r['first_rigid_s']:.1f} | "
                 f"{r['first_rigid_iterations']}"
                 f"{'' if r['first_rigid_converged'] else ' (cap, not converged)'}"
                 if "first_rigid_s" in r else "- | - | -")
        floppy = (f"{r['floppy_step_s']:.2f} | {r['floppy_step_iterations']:.0f}"
                  if "floppy_step_s" in r else "- | -")
        print(f"| {W} | {r['nodes']} | {r['bonds']} | {r['generate_s']:.2f} | "
              f"{r['ms_per_iteration']:.3f} | {floppy} | {rigid} | {r['peak_rss_mb']:.0f} |",
              flush=True)
    print(f"\nfitted exponents against N: FIRE cost per iteration {_fit(rows, 'ms_per_iteration')},"
          f" first rigid step iterations {_fit(rows, 'first_rigid_iterations')}, "
          f"peak memory {_fit(rows, 'peak_rss_mb')}")


if __name__ == "__main__":
    sys.exit(main())
