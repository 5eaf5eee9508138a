"""``lmpfiber sample``: generate a network, find gamma_c both ways, sweep, write the record."""

from __future__ import annotations

import argparse
import sys

from ..jobs import SampleJob
from ..protocol import preset
from .options import (add_dump, add_minimizer, add_model, add_output, add_protocol, minimizer,
                      model_params, protocol)
from .progress import bar, protocol_steps


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sample", help="generate a network, find gamma_c both ways, sweep from "
                                      "it and write the sample record")
    add_model(p)
    add_protocol(p)
    add_minimizer(p, preset("paper").minimizer)
    p.add_argument("--kappa", type=float, default=0.0,
                   help="bending rigidity along fibers, energy x length (default 0: central "
                        "forces). > 0: central-force gamma_c first, then sweeps below and above "
                        "it with bending (FIRE polish instead of newton); stem gets _kappa<K>")
    add_dump(p, "gamma = 0, the floppy bracketing states and the sweep from gamma_c (the "
                "first is the critical state) of each direction; kappa > 0: the bending "
                "sweeps. The record names the trajectory")
    add_output(p, "folder of the records", folder=True)
    p.add_argument("--force", action="store_true", help="redo a sample whose record exists")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    job = SampleJob(args.model, model_params(args), kappa=args.kappa, mu=args.mu,
                    protocol=protocol(args),
                    minimizer=minimizer(args, preset(args.preset).minimizer))
    n = len(job.protocol.excess_strains())
    bisections = job.protocol.bisections
    per_direction = bisections + (2 + 2 * n if job.kappa else n)
    progress = bar(1 + int(bool(job.kappa)) + 2 * per_direction, job.stem, args.quiet)
    try:
        path, result = job.write(args.output, force=args.force,
                                 on_step=protocol_steps(progress, bisections), dump=args.dump,
                                 dump_every=args.dump_every)
    finally:
        progress.close()
    if result is None:
        print(f"{path}: record exists, skipped (--force to redo)", file=sys.stderr)
        return
    run, c = result.run, result.run.critical
    what = f"kappa~ = {run.kappa_reduced:.3g}, central-force " if job.kappa else ""
    seconds = run.seconds["total"] if job.kappa else run.seconds
    print(f"{path}: {what}gamma_c = {c[1].gamma_c:.9g} / {c[-1].gamma_c:.9g}, K_c = "
          f"{c[1].K_c:.4g} / {c[-1].K_c:.4g} (positive / negative), {seconds:.1f} s",
          file=sys.stderr)
