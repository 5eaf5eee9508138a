"""``lmpfiber generate``: build a network and write a LAMMPS data file."""

from __future__ import annotations

import argparse
import sys

from ..io import write_data
from ..models import generate
from .options import add_model, add_output, model_params


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate", help="build a network and write a LAMMPS data file")
    add_model(p)
    add_output(p, "data file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    params = model_params(args)
    net = generate(args.model, **params)
    options = " ".join(f"{k}={v}" for k, v in params.items())
    write_data(net, args.output, mu=1.0, title=f"lmpfiber {args.model} {options}")
    print(f"{args.output}: {net}", file=sys.stderr)
