"""``lmpfiber critical``: gamma_c of a data file by step-wise shear and bisection (JSON out)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..engines.lammps import LammpsShear
from ..io import read_data
from ..protocol import critical_strain, preset
from ..records import read_journal
from .options import add_data, add_minimizer, add_protocol, minimizer, output, protocol
from .progress import bar, protocol_steps


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("critical", help="critical strain by step-wise shear and bisection; "
                                        "prints one JSON object")
    add_data(p)
    p.add_argument("--negative", action="store_true", help="shear in the negative direction")
    add_protocol(p)
    add_minimizer(p, preset("paper").minimizer)
    p.add_argument("--journal", type=output("--journal"), default=None,
                   help="journal file: a killed run given the same file resumes where it "
                        "stopped; kept afterwards (default: none)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    chosen = protocol(args)
    if args.journal is not None and args.journal.exists():
        read_journal(args.journal)  # a damaged or foreign journal refused before any computing
    net = read_data(args.data, dim=args.dim)
    progress = bar(1 + chosen.bisections + 2, Path(args.data).stem, args.quiet)
    try:
        with LammpsShear(net, minimizer=minimizer(args, preset(args.preset).minimizer),
                         mu=args.mu) as sim:
            result = critical_strain(sim, chosen, direction=-1 if args.negative else 1,
                                     on_step=protocol_steps(progress, chosen.bisections),
                                     journal=args.journal)
    finally:
        progress.close()
    print(json.dumps({"data": str(args.data), **result.as_dict()}))
