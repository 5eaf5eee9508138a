"""The LAMMPS input decks of ``templates/``: their paths, variables and runs.

LAMMPS errors become :class:`~lmpfiber.errors.LammpsError`; those that say atoms or bond
partners were lost (a bond beyond the ghost shell, atoms that flew off) and non-numeric
coordinates become :class:`~lmpfiber.errors.LostAtomsError` and
:class:`~lmpfiber.errors.NonFiniteError`.
"""

from __future__ import annotations

from pathlib import Path

from ...errors import LammpsError, LostAtomsError, NonFiniteError
from ...paths import template_dir

#: Fragments of LAMMPS error messages and the exception each maps to.
_KINDS = (("Lost atoms", LostAtomsError), ("Bond atoms missing", LostAtomsError),
          ("Bond atom missing", LostAtomsError), ("Angle atoms missing", LostAtomsError),
          ("Out of range atoms", LostAtomsError), ("Non-numeric", NonFiniteError))


def deck(name: str) -> Path:
    """Path of one deck, e.g. ``deck("step")`` for ``step.lmp``."""
    path = template_dir() / f"{name}.lmp"
    if not path.is_file():
        raise FileNotFoundError(f"template deck {path} is missing from the installation")
    return path


def lammps_failure(message: str) -> LammpsError | NonFiniteError:
    """The typed exception of a LAMMPS error ``message`` (module docstring), on one line."""
    kind = next((k for fragment, k in _KINDS if fragment in message), LammpsError)
    return kind(" ".join(message.split()))


def set_variables(lmp, **variables) -> None:
    """Set deck variables as LAMMPS string variables (floats written exactly)."""
    for name, value in variables.items():
        text = repr(float(value)) if isinstance(value, float) else str(value)
        cmd = f"variable {name} string {text}"
        try:
            lmp.command(cmd)
        except Exception as exc:  # LAMMPS raises plain Exception
            raise lammps_failure(f"LAMMPS failed on '{cmd}': {exc}") from exc


def run_deck(lmp, name: str) -> None:
    """Run ``templates/<name>.lmp`` in the LAMMPS instance ``lmp``."""
    try:
        lmp.file(str(deck(name)))
    except Exception as exc:
        raise lammps_failure(f"LAMMPS failed in deck {name}.lmp: {exc}") from exc
