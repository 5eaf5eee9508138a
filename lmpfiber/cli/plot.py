"""``lmpfiber plot``: figures of sample records (PNG, PDF, SVG, ...)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..records import read_record
from .options import FIGURE_SUFFIXES, add_output


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="one sample: E, sigma, K vs gamma - gamma_c and psi vs "
                                    "gamma; several or bending records of one network: K vs "
                                    "|gamma - gamma_c| per kappa (PNG, PDF, SVG, ...)")
    p.add_argument("records", type=Path, nargs="+", help="sample records (<stem>.json)")
    add_output(p, "figure to write (.png, .pdf, .svg, ...: the format of its suffix)",
               suffixes=FIGURE_SUFFIXES)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    from ..analysis.sample_plots import plot_bending, plot_record
    records = [read_record(path) for path in args.records]
    if len(records) == 1 and records[0].kappa == 0:
        plot_record(records[0], args.output)
    else:
        plot_bending(records, args.output)
    print(f"{args.output}: written", file=sys.stderr)
