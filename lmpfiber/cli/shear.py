"""``lmpfiber shear``: a quasi-static simple-shear sweep of a data file into a CSV table."""

from __future__ import annotations

import argparse
import sys
from itertools import count

from ..engines.lammps import LammpsShear, Minimizer
from ..io import read_data
from ..io.atomic import atomic_path
from ..protocol import strain_grid, sweep
from .options import add_data, add_dump, add_minimizer, add_output, minimizer, number
from .progress import bar


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("shear", help="quasi-static simple shear sweep of a data file")
    add_data(p)
    p.add_argument("--gamma-max", type=float, required=True, help="final strain (sign = direction)")
    p.add_argument("--dgamma", type=number("--dgamma"), default=0.01,
                   help="strain step (default 0.01)")
    p.add_argument("--kappa", type=float, default=0.0,
                   help="bending rigidity along fibers, energy x length (default 0: central "
                        "forces, no angle terms)")
    add_minimizer(p, Minimizer())
    add_dump(p, "the relaxed states (gamma = 0 and every step)")
    add_output(p, "CSV table to write")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    net = read_data(args.data, dim=args.dim)
    grid = strain_grid(args.gamma_max, args.dgamma)
    progress = bar(len(grid) + 1, "shear", args.quiet)
    with LammpsShear(net, minimizer=minimizer(args, Minimizer()), mu=args.mu,
                     kappa=args.kappa, dump=args.dump) as sim:

        rows = count()

        def record(row: dict) -> None:
            # a frame of every dump_every-th state from the first, as templates/shear.lmp
            if next(rows) % args.dump_every == 0 and args.dump is not None:
                sim.write_frame()
            progress.update(1)

        table = sweep(sim, grid, progress=record)
    progress.close()
    with atomic_path(args.output) as tmp:
        table.to_csv(tmp, index=False, float_format="%.17g")
    bad = int((~table["converged"]).sum())
    print(f"{args.output}: {len(table)} steps, {bad} not converged", file=sys.stderr)
    if args.dump is not None:
        print(f"{sim.trajectory.atoms}: {sim.frames} frames", file=sys.stderr)
