"""Engines: what holds a network at a strain and relaxes it.

:class:`ShearEngine` is the protocol every engine implements; :mod:`.lammps` runs LAMMPS
(imported lazily), :mod:`.reference` is the independent numpy/scipy check.
"""

from .base import ShearEngine, StepResult, check_loosen

__all__ = ["ShearEngine", "StepResult", "check_loosen"]
