"""Where the package's data lives: the LAMMPS input decks (``templates/``).

In a wheel the decks are package data, ``lmpfiber/templates/``; in a source checkout (an
editable install, or Python started in the repository) they are the repository's top-level
``templates/`` folder beside the package.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def template_dir() -> Path:
    """Folder holding ``shear.lmp`` and its include files (``setup``, ``step``, ``relax``)."""
    installed = _PACKAGE / "templates"
    if (installed / "shear.lmp").is_file():
        return installed
    checkout = _PACKAGE.parent / "templates"
    if (checkout / "shear.lmp").is_file():
        return checkout
    raise FileNotFoundError(f"the LAMMPS decks are missing: neither {installed} nor {checkout} "
                            "holds shear.lmp")
