"""``lmpfiber templates``: print the folder of the LAMMPS input decks."""

from __future__ import annotations

import argparse

from ..paths import template_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("templates", help="print the folder of the LAMMPS input decks")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    print(template_dir())
