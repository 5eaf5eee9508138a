"""Command line: one small module per command, each a thin layer over the library.

Every command module has ``register(sub)``, adding its parser with ``func=run``. :func:`main`
is the one place that turns what goes wrong into what the user reads (``docs/errors.md``):
a lmpfiber error or an operating-system error (a file that cannot be read or written) is one
line on stderr and exit status 2, a parameter named by its command-line flag; Ctrl-C and
SIGTERM end the command with "interrupted" (status 130 and 143), saying whether a rerun
resumes; warnings and the library's notices (a journal resumed or repaired) are one line each.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
import warnings
from typing import Iterator

from ..errors import LmpfiberError, ParameterError
from . import critical, draw, generate, movie, picture, plot, report, sample, shear, study, templates
from .options import Parser

#: The command modules, in the order of ``lmpfiber --help``.
COMMANDS = (generate, shear, templates, draw, critical, sample, study, plot, picture, movie, report)


def build_parser() -> Parser:
    parser = Parser(prog="lmpfiber", description="Athermal fiber networks with LAMMPS.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def flags(parser: argparse.ArgumentParser, command: str) -> dict[str, str]:
    """Destination -> command-line flag of the options of ``command`` (its long form)."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: max(a.option_strings, key=len) for a in sub.choices[command]._actions
            if a.option_strings}


def _resumable(args: argparse.Namespace) -> bool:
    return args.command == "sample" or getattr(args, "journal", None) is not None


@contextlib.contextmanager
def _reporting(command: str) -> Iterator[None]:
    """Notices of the ``lmpfiber`` logger and warnings as one line each on stderr, SIGTERM as
    :class:`SystemExit` (so that exit handlers, which finalize MPI, run), for one command."""
    prefix = f"lmpfiber {command}"
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(f"{prefix}: %(message)s"))
    logger = logging.getLogger("lmpfiber")
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)

    def show(message, category, *_args, **_kwargs) -> None:
        print(f"{prefix}: warning: {message}", file=sys.stderr)

    def terminate(signum, frame) -> None:
        raise SystemExit(128 + signum)

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, terminate) if main_thread else None
    try:
        with warnings.catch_warnings():
            warnings.showwarning = show
            yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def main(argv: list[str] | None = None) -> int:
    """Run one command; 0 on success, 2 (one line on stderr) on a lmpfiber or file error,
    130 on Ctrl-C, 143 on SIGTERM."""
    parser = build_parser()
    args = parser.parse_args(argv)
    prefix = f"lmpfiber {args.command}"
    with _reporting(args.command):
        try:
            args.func(args)
        except KeyboardInterrupt:
            hint = "; rerun the same command to resume" if _resumable(args) else ""
            print(f"{prefix}: interrupted{hint}", file=sys.stderr)
            return 130
        except SystemExit as exc:
            if exc.code == 128 + signal.SIGTERM:
                hint = "; rerun the same command to resume" if _resumable(args) else ""
                print(f"{prefix}: terminated{hint}", file=sys.stderr)
            raise
        except ParameterError as exc:
            named = exc.renamed(flags(parser, args.command).get(exc.name, exc.name))
            print(f"{prefix}: error: {named}", file=sys.stderr)
            return 2
        except LmpfiberError as exc:
            print(f"{prefix}: error: {exc}", file=sys.stderr)
            return 2
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            print(f"{prefix}: error: {where}{exc.strerror or exc}", file=sys.stderr)
            return 2
    return 0


__all__ = ["main", "build_parser", "flags", "COMMANDS"]
