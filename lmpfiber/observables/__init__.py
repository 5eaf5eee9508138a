"""Observables of relaxed states: bond forces and their statistics, nonaffinity, and the
registry of what the protocol records (:mod:`.registry`)."""

from .forces import (PSI_REL_TOL, bond_tensions, force_histogram, force_moments,
                     participation)
from .nonaffinity import differential_nonaffinity, nonaffine_displacements
from .registry import OBSERVABLES, RelaxedState, observe, register, unregister

__all__ = ["PSI_REL_TOL", "bond_tensions", "participation", "force_moments", "force_histogram",
           "nonaffine_displacements", "differential_nonaffinity", "OBSERVABLES",
           "RelaxedState", "observe", "register", "unregister"]
