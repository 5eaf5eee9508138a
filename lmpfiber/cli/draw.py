"""``lmpfiber draw``: a picture of a data file, bonds drawn through the periodic box."""

from __future__ import annotations

import argparse
import sys

from ..io import read_data
from .options import FIGURE_SUFFIXES, add_data, add_output


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("draw", help="picture (PNG, PDF, SVG, ...) of a data file, bonds "
                                    "through the periodic box")
    add_data(p)
    p.add_argument("--color-by", choices=("none", "fiber", "l0"), default="none",
                   help="bond colour: none, fiber id or rest length (default none)")
    p.add_argument("--dpi", type=int, default=200, help="resolution (default 200)")
    add_output(p, "figure to write (.png, .pdf, .svg, ...: the format of its suffix)",
               suffixes=FIGURE_SUFFIXES)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    from ..analysis.snapshot import snapshot
    net = read_data(args.data, dim=args.dim)
    values = {"none": None, "fiber": net.fibers, "l0": net.rest_lengths}[args.color_by]
    snapshot(net, args.output, values=values, label=None if values is None else args.color_by,
             cmap="tab20" if args.color_by == "fiber" else "viridis", title=args.data.name,
             dpi=args.dpi)
    print(f"{args.output}: {net}", file=sys.stderr)
