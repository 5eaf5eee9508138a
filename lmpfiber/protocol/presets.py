"""Named presets: the protocol and the relaxation that the API and the command line share.

``paper``: the paper's protocol (:meth:`Protocol.paper`: threshold 1e-9, 20 bisections,
settled rigidity) relaxed by FIRE and the Newton ladder (``Minimizer(polish="newton")``, the
production relaxation, ``docs/relaxation.md``). ``fast``: :meth:`Protocol.fast`, the same
relaxation, for previews. :func:`lmpfiber.jobs.SampleJob`, ``lmpfiber critical`` and
``lmpfiber sample`` default to ``paper``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..engines.lammps.minimizer import Minimizer
from ..errors import check_choice
from .config import Protocol


@dataclass(frozen=True)
class Preset:
    """A protocol and the LAMMPS relaxation it is run with."""

    name: str
    protocol: Protocol
    minimizer: Minimizer


#: The presets by name.
PRESETS: dict[str, Preset] = {
    "paper": Preset("paper", Protocol.paper(), Minimizer(polish="newton")),
    "fast": Preset("fast", Protocol.fast(), Minimizer(polish="newton")),
}


def preset(name: str) -> Preset:
    """The preset ``name``; :class:`ParameterError` listing the known ones."""
    return PRESETS[check_choice("preset", name, PRESETS)]
