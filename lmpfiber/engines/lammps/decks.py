"""The LAMMPS input decks of ``templates/``: their paths, variables and runs."""

from __future__ import annotations

from pathlib import Path

from ...errors import LammpsError
from ...paths import template_dir


def deck(name: str) -> Path:
    """Path of one deck, e.g. ``deck("step")`` for ``step.lmp``."""
    path = template_dir() / f"{name}.lmp"
    if not path.is_file():
        raise FileNotFoundError(f"template deck {path} is missing from the installation")
    return path


def set_variables(lmp, **variables) -> None:
    """Set deck variables as LAMMPS string variables (floats written exactly)."""
    for name, value in variables.items():
        text = repr(float(value)) if isinstance(value, float) else str(value)
        cmd = f"variable {name} string {text}"
        try:
            lmp.command(cmd)
        except Exception as exc:  # LAMMPS raises plain Exception
            raise LammpsError(f"LAMMPS failed on '{cmd}': {exc}") from exc


def run_deck(lmp, name: str) -> None:
    """Run ``templates/<name>.lmp`` in the LAMMPS instance ``lmp``."""
    try:
        lmp.file(str(deck(name)))
    except Exception as exc:
        raise LammpsError(f"LAMMPS failed in deck {name}.lmp: {exc}") from exc
