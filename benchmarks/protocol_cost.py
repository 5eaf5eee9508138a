"""Wall time of the per-sample protocol (lmpfiber sample) and its split, for several sizes.

    python benchmarks/protocol_cost.py --W 20 50 100 --seed 1 [--z 3.3] [--min fire]
        [--polish newton] [--settle 0.25] [--newton-maxiter 2000] [--newton-after N] [--log]
        [--bracketing-only] [--direction 1|-1] [--search bisection|interpolated] [--bisections 20]
        [--journal DIR [--keep-journal]]

Runs the full protocol (both directions: bracketing, bisection, sweep) with LAMMPS on one
triangular network per size and prints a markdown table, one row as each size finishes. The
wall column is the sum of the relaxations' recorded wall times; CPU and its split are their
recorded process times (LAMMPS runs in-process, one MPI rank; a resumed run counts the
replayed states' CPU as recorded, NaN from journals older than that record), the better
measure on a shared machine; peak RSS is the process's so far (sizes
run in the order given). ``--log`` prints one line per relaxed state to stderr (CPU seconds
so far, phase, gamma, sigma_xy, rigid/settled, iterations, force 2-norm), to see where a
long run spends its time. ``--bracketing-only`` stops each size at its first rigid
bracketing state (of ``--direction``, default +1) and prints that part's cost and the peak
memory instead: it shows that a large network (W = 200) runs, where a whole sample would not
fit the time. ``--direction`` runs one shear direction only (each starts from the relaxed
gamma = 0 state, so the two directions of a large sample can run as two processes; their
CPU times add up). ``--journal DIR`` keeps one journal per run there (named by size, z, seed,
direction, a non-default search, bisection count and newton_after), so a killed run resumes;
``--keep-journal`` keeps it after the row is printed, so that a rerun replays the finished
run.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

from lmpfiber.cli.options import settle_value
from lmpfiber.models import triangular
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.protocol import PHASES, SEARCHES, Protocol, run_sample
from lmpfiber.solvers.ladder import NewtonLadder


def _logger(c0: float):
    def log(row: dict) -> None:
        print(f"{time.process_time() - c0:9.1f} s {row['direction']:+d} {row['phase']:10s} "
              f"gamma {row['gamma']:.10f} sigma_xy {row['sigma_xy']:+.3e} rigid {row['rigid']:d} "
              f"settled {row['settled']:d} runs {row['runs']} iterations {row['iterations']} "
              f"fnorm {row['fnorm']:.2e}",
              file=sys.stderr, flush=True)
    return log


class _FirstRigid(Exception):
    """Raised by the --bracketing-only step callback at the first rigid state."""


def _bracketing_only(W: int, net, minimizer: Minimizer, protocol: Protocol, log,
                     direction: int) -> None:
    rows: list[dict] = []

    def step(row: dict) -> None:
        rows.append(row)
        if log is not None:
            log(row)
        if row["phase"] == "bracketing" and row["rigid"]:
            raise _FirstRigid

    t0, c0 = time.perf_counter(), time.process_time()
    with LammpsShear(net, minimizer=minimizer) as sim:
        try:
            run_sample(sim, protocol, directions=(direction,), on_step=step)
        except _FirstRigid:
            pass
        ftol = sim.ftol
    last = rows[-1]
    print(f"| {W} | {net.n_nodes} | {net.n_bonds} | {ftol:.2g} | {time.perf_counter() - t0:.1f} | "
          f"{time.process_time() - c0:.1f} | {len(rows) - 2} | {last['gamma']:.2f} | "
          f"{last['iterations']} | {sum(r['iterations'] for r in rows)} | "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} |", flush=True)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, nargs="+", default=[20, 50, 100])
    ap.add_argument("--z", type=float, default=3.3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--min", dest="style", default="fire")
    ap.add_argument("--polish", default="newton", help="Minimizer.polish ('none': off)")
    ap.add_argument("--settle", type=settle_value, default=None,
                    help="Protocol.settle, a number or 'off' (default off)")
    ap.add_argument("--search", choices=SEARCHES, default="bisection",
                    help="Protocol.search: trial placement in the bracket (default bisection)")
    ap.add_argument("--bisections", type=int, default=Protocol().bisections,
                    help="Protocol.bisections (default %(default)s, the paper's)")
    ap.add_argument("--newton-maxiter", type=int, default=NewtonLadder().max_cap)
    ap.add_argument("--newton-after", type=int, default=NewtonLadder().style_budget)
    ap.add_argument("--log", action="store_true", help="one line per relaxed state on stderr")
    ap.add_argument("--bracketing-only", action="store_true",
                    help="stop at the first rigid bracketing state (of --direction, default +1)")
    ap.add_argument("--direction", type=int, choices=(1, -1), default=None,
                    help="one shear direction only (default both)")
    ap.add_argument("--journal", type=Path, default=None,
                    help="folder of run journals: a killed run resumes from its journal, "
                         "deleted once its row is printed (wall = recorded wall time of all "
                         "states; CPU counts this process only)")
    ap.add_argument("--keep-journal", action="store_true",
                    help="keep the journal after the row is printed (a rerun replays it)")
    args = ap.parse_args(argv)
    if args.keep_journal and args.journal is None:
        ap.error("--keep-journal needs --journal DIR")
    protocol = Protocol(settle=args.settle, search=args.search, bisections=args.bisections)
    minimizer = Minimizer(style=args.style, polish=None if args.polish == "none" else args.polish,
                          ladder=NewtonLadder(max_cap=args.newton_maxiter,
                                              style_budget=args.newton_after))
    print(f"protocol: {protocol}; minimizer: {minimizer}; z = {args.z}, seed = {args.seed}\n")
    if args.bracketing_only:
        print("| W | nodes | bonds | ftol | wall (s) | CPU (s) | floppy steps | first rigid gamma "
              "| its iterations | iterations in all | peak RSS (MB) |")
        print("|---|---|---|---|---|---|---|---|---|---|---|", flush=True)
        for W in args.W:
            net = triangular(W=W, z=args.z, seed=args.seed)
            _bracketing_only(W, net, minimizer, protocol,
                             _logger(time.process_time()) if args.log else None,
                             args.direction or 1)
        return
    print("| W | nodes | bonds | wall (s) | CPU (s) | CPU bracketing (s) | CPU bisection (s) | "
          "CPU sweep (s) | "
          "minimizations | iterations | gamma_c (+/-) | K_c (+/-) | peak RSS so far (MB) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|", flush=True)
    for W in args.W:
        net = triangular(W=W, z=args.z, seed=args.seed)
        c0 = time.process_time()
        with LammpsShear(net, minimizer=minimizer) as sim:
            directions = (1, -1) if args.direction is None else (args.direction,)
            journal = None if args.journal is None else (
                args.journal / (f"W{W}_z{args.z:g}_seed{args.seed}_d{args.direction or 0}"
                                + ("" if args.search == "bisection" else f"_{args.search}")
                                + ("" if args.bisections == Protocol().bisections
                                   else f"_b{args.bisections}")
                                + ("" if args.newton_after == NewtonLadder().style_budget
                                   else f"_na{args.newton_after}")
                                + ".journal"))
            run = run_sample(sim, protocol, on_step=_logger(c0) if args.log else None,
                             directions=directions, journal=journal)
        total, cpu = run.seconds, run.cpu_seconds
        split = [sum(c.cpu_seconds[p] for c in run.critical.values()) for p in PHASES]
        t = run.table
        c = run.critical
        gamma_c = " / ".join(f"{c[d].gamma_c:.6f}" if d in c else "-" for d in (1, -1))
        K_c = " / ".join(f"{c[d].K_c:.4f}" if d in c else "-" for d in (1, -1))
        print(f"| {W} | {net.n_nodes} | {net.n_bonds} | {total:.1f} | {cpu:.1f} | "
              + " | ".join(f"{s:.1f}" for s in split)
              + f" | {int(t['runs'].sum())} | {int(t['iterations'].sum())} | {gamma_c} | {K_c} | "
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} |", flush=True)
        for d, r in c.items():
            kept = int((~t["converged"] & (t["phase"] == "sweep") & (t["direction"] == d)).sum())
            print(f"direction {d:+d}: {r.bisections} bisection steps, bracket width "
                  f"{r.width:.2g}, bisection stop: {r.bisection_stop}; "
                  f"{kept} sweep states kept unconverged (stress resolved); "
                  f"sweep stop: {r.sweep_stop}", flush=True)
        if journal is not None and not args.keep_journal:
            journal.unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main())
