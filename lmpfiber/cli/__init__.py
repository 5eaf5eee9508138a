"""Command line: one small module per command, each a thin layer over the library.

Every command module has ``register(sub)``, adding its parser with ``func=run``. Errors are
one line with exit status 2.
"""

from __future__ import annotations

import sys

from ..errors import LmpfiberError
from . import critical, draw, generate, movie, picture, plot, report, sample, shear, templates
from .options import Parser

#: The command modules, in the order of ``lmpfiber --help``.
COMMANDS = (generate, shear, templates, draw, critical, sample, plot, picture, movie, report)


def build_parser() -> Parser:
    parser = Parser(prog="lmpfiber", description="Athermal fiber networks with LAMMPS.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; 0 on success, 2 (one line on stderr) on a lmpfiber error."""
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (LmpfiberError, FileNotFoundError) as exc:
        print(f"lmpfiber {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


__all__ = ["main", "build_parser", "COMMANDS"]
