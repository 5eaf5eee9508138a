"""Where the cost of gamma_c goes: minimizations of the bisection steps near gamma_c.

    python benchmarks/near_critical.py [--W 50] [--seed 1] [--steps 8] [--polish newton]

Triangular z = 3.3. Brackets gamma_c by dgamma = 0.01 with the default protocol minimizer
(FIRE to ftol 1e-12, ``--polish`` newton or fire), then runs ``--steps`` bisection steps,
each restarted from the last floppy state as :mod:`lmpfiber.protocol` does, and prints one
row per step: strain, distance to the final bracket, rigid or floppy, sigma_xy, energy,
minimizer iterations, wall time and the minimizer's stop chain. Then, with ``--from-rigid``,
it repeats the rigid steps starting from the first rigid bracketing state (unsheared to the
step's strain) instead of the last floppy one, to show whether that start changes the state.
With ``--ladder N`` it repeats the first N rigid steps from their floppy start with plain FIRE
along a ladder of force tolerances 1e-5 .. 1e-12, one row per rung (cumulative iterations,
E, sigma_xy, CPU time): how early the stress of a rigid state settles
(``Protocol(settle=...)``).
"""

from __future__ import annotations

import argparse
import sys
import time

from lmpfiber.models import triangular
from lmpfiber.engines.lammps import LammpsShear, Minimizer

THRESHOLD = 1e-9


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--polish", default="newton")
    ap.add_argument("--from-rigid", action="store_true")
    ap.add_argument("--ladder", type=int, default=0)
    args = ap.parse_args(argv)
    net = triangular(W=args.W, z=3.3, seed=args.seed)
    sim = LammpsShear(net, minimizer=Minimizer(polish=args.polish))
    sim.relax()
    floppy, lo, gamma = sim.save_state(), 0.0, 0.0
    t0 = time.perf_counter()
    while True:
        gamma = round(gamma + 0.01, 10)
        step = sim.step_to(gamma)
        if abs(step.sigma("xy")) >= THRESHOLD:
            break
        floppy, lo = sim.save_state(), gamma
    hi, rigid_state = gamma, sim.save_state()
    print(f"W = {args.W}, seed {args.seed}, {net.n_nodes} nodes; bracket [{lo}, {hi}] in "
          f"{time.perf_counter() - t0:.1f} s; minimizer {sim.minimizer}\n")
    print("| step | gamma | rigid | sigma_xy | energy | iterations | wall (s) | stop |")
    print("|---|---|---|---|---|---|---|---|", flush=True)
    rigid_rows = []
    for k in range(args.steps):
        mid = 0.5 * (lo + hi)
        sim.restore_state(floppy)
        t0 = time.perf_counter()
        step = sim.step_to(mid)
        seconds = time.perf_counter() - t0
        rigid = abs(step.sigma("xy")) >= THRESHOLD
        print(f"| {k + 1} | {mid:.10f} | {'rigid' if rigid else 'floppy'} | "
              f"{step.sigma('xy'):.3e} | {step.energy:.3e} | {step.iterations} | "
              f"{seconds:.1f} | {step.stop} |", flush=True)
        if rigid:
            hi = mid
            rigid_rows.append((mid, step, floppy))
        else:
            floppy, lo = sim.save_state(), mid
    if args.from_rigid:
        print("\nRigid steps restarted from the first rigid bracketing state:\n")
        print("| gamma | sigma_xy (from floppy) | sigma_xy (from rigid) | iterations | wall (s) |")
        print("|---|---|---|---|---|", flush=True)
        for mid, step, _ in rigid_rows:
            sim.restore_state(rigid_state)
            t0 = time.perf_counter()
            other = sim.step_to(mid)
            print(f"| {mid:.10f} | {step.sigma('xy'):.3e} | {other.sigma('xy'):.3e} | "
                  f"{other.iterations} | {time.perf_counter() - t0:.1f} |", flush=True)
    if args.ladder:
        _ladder(net, rigid_rows[: args.ladder])
    sim.close()


def _ladder(net, rigid_rows) -> None:
    """Plain FIRE along ftol 1e-5 .. 1e-12 from each rigid step's floppy start."""
    print("\nRigid steps again from their floppy start, plain FIRE along an ftol ladder:\n")
    print("| gamma | ftol | fnorm | converged | iterations (cumulative) | energy | sigma_xy | "
          "CPU (s, cumulative) |")
    print("|---|---|---|---|---|---|---|---|", flush=True)
    with LammpsShear(net, minimizer=Minimizer(polish=None)) as fire:
        for mid, _, floppy in rigid_rows:
            fire.restore_state(floppy)
            iterations, c0 = 0, time.process_time()
            for k in range(7, -1, -1):  # loosen 1e7 .. 1: ftol 1e-5 .. 1e-12
                step = fire.step_to(mid, 10.0 ** k) if k == 7 else fire.relax(10.0 ** k)
                iterations += step.iterations
                print(f"| {mid:.10f} | {fire.minimizer.ftol * 10.0 ** k:.0e} | "
                      f"{step.fnorm:.2e} | {step.converged} | {iterations} | "
                      f"{step.energy:.6e} | {step.sigma('xy'):.6e} | "
                      f"{time.process_time() - c0:.1f} |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
