"""Independent numpy/scipy implementation of the network physics (paper Eqs. 1-3).

:mod:`.energy` holds the pure energy, gradient, Hessian and stress functions;
:class:`ReferenceShear` is the scipy quasi-static shear engine used to check LAMMPS and
:func:`newton_polish` its Hessian-based minimizer (:func:`polish_bonds` applies it to
positions from LAMMPS); :mod:`.bending` the exact bending terms.
"""

from .bending import (bending_energy, bending_gradient, bending_hessian, bending_stress,
                      deflections)
from .energy import (bond_geometry, energy, energy_and_gradient, energy_change, gradient, hessian,
                     stress)
from .engine import ReferenceShear, ReferenceState, newton_polish, objective, polish_bonds

__all__ = ["bending_energy", "bending_gradient", "bending_hessian", "bending_stress",
           "deflections", "bond_geometry", "energy", "energy_and_gradient", "energy_change",
           "gradient", "hessian", "stress",
           "ReferenceShear", "ReferenceState", "newton_polish", "objective", "polish_bonds"]
