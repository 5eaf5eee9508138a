"""``lmpfiber report SOURCE... -o OUT``: the paper's fits and figures from study stores or tables.

A thin layer over :func:`lmpfiber.analysis.report.report`; hooked into the command line by
:func:`register`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import ParameterError
from .options import add_output

#: Command-line flag of each :class:`lmpfiber.analysis.pipeline.Options` field.
FLAGS = {"n_bootstrap": "--bootstrap", "seed": "--seed", "nu": "--nu",
         "collapse_range": "--collapse-range", "coarse": "--coarse",
         "off_critical": "--off-critical", "formats": "--formats"}


def register(sub) -> None:
    """Add the ``report`` subcommand to the argparse subparsers ``sub``."""
    from ..analysis.bootstrap import N_RESAMPLES, SEED
    from ..analysis.ensemble import OFF_CRITICAL
    from ..analysis.scaling import COLLAPSE_RANGE
    p = sub.add_parser("report", help="ensemble statistics, exponents with bootstrap errors, "
                                      "collapses and the paper's figures of a study store or "
                                      "a table of relaxed states")
    p.add_argument("source", type=Path, nargs="+",
                   help="study store folder, or a .parquet/.csv table (one row per state); "
                        "several are analysed as one table (e.g. one per model: Fig. 7b "
                        "compares them, the exponents are those of the largest system)")
    add_output(p, "folder to write report.md, summary.json and the figures into",
               folder=True)
    p.add_argument("--bootstrap", type=int, default=N_RESAMPLES,
                   help=f"bootstrap resamples of the seeds of each W (default {N_RESAMPLES})")
    p.add_argument("--seed", type=int, default=SEED,
                   help=f"seed of the bootstrap (default {SEED})")
    p.add_argument("--nu", type=float, default=None,
                   help="fix the correlation-length exponent instead of fitting it")
    p.add_argument("--collapse-range", type=float, nargs=2, metavar=("LO", "HI"),
                   default=COLLAPSE_RANGE, help="|gamma - gamma_c| range of the collapses "
                   f"(default {COLLAPSE_RANGE[0]:g} {COLLAPSE_RANGE[1]:g})")
    p.add_argument("--coarse", type=int, default=2,
                   help="points of the mean dGamma averaged together before its collapse "
                        "(paper Fig. A5b: 2)")
    p.add_argument("--off-critical", type=float, default=OFF_CRITICAL,
                   help=f"|gamma - gamma_c| of the off-critical relative variance (default "
                        f"{OFF_CRITICAL:g})")
    p.add_argument("--formats", default="png,pdf",
                   help="comma-separated figure formats (default png,pdf)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Write the report of ``args.source`` into ``args.output`` and print its main values."""
    from ..analysis.pipeline import Options
    from ..analysis.report import report
    from ..analysis.report_text import pm
    try:
        options = Options(n_bootstrap=args.bootstrap, seed=args.seed, nu=args.nu,
                          collapse_range=tuple(args.collapse_range), coarse=args.coarse,
                          off_critical=args.off_critical,
                          formats=tuple(f.strip() for f in args.formats.split(",") if f.strip()))
    except ParameterError as exc:
        raise exc.renamed(FLAGS.get(exc.name, exc.name)) from None
    s = report(args.source[0] if len(args.source) == 1 else args.source, args.output, options)
    print(f"wrote {args.output / 'report.md'}, summary.json and {len(s['figures'])} figures")
    for key in ("f", "nu", "lambda", "phi", "Kc_over_rho_inf"):
        if s.get(key) is not None:
            print(f"  {key} = {pm(s[key], s.get(f'{key}_err'))}")
