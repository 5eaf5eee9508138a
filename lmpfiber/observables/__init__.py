"""Observables of relaxed states: bond forces and their statistics, nonaffinity."""

from .forces import (PSI_REL_TOL, bond_tensions, force_histogram, force_moments,
                     participation)
from .nonaffinity import differential_nonaffinity, nonaffine_displacements

__all__ = ["PSI_REL_TOL", "bond_tensions", "participation", "force_moments", "force_histogram",
           "nonaffine_displacements", "differential_nonaffinity"]
