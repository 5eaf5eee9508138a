"""LAMMPS engine: lazy module loading, input decks and the quasi-static shear driver.

Importing this package does not import LAMMPS; the module is loaded on first use.
"""

from __future__ import annotations

from .decks import deck, template_dir
from .driver import LammpsShear, LammpsState
from .minimizer import Minimizer

__all__ = ["LammpsShear", "LammpsState", "Minimizer", "deck", "template_dir", "lammps_version"]


def lammps_version() -> int:
    """LAMMPS version number (e.g. 20250722) of the installed module."""
    from .library import new_instance
    lmp = new_instance()
    try:
        return lmp.version()
    finally:
        lmp.close()
