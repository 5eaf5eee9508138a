"""The independent reference engine: numpy/scipy quasi-static shear (paper Eqs. 1-3).

:class:`ReferenceShear` relaxes with scipy's L-BFGS-B and its own damped Newton
(:mod:`.minimize`) on the bond energy of :mod:`lmpfiber.physics.energy`, plus the exact
bending terms of :mod:`.bending`. It imports no production solver and no LAMMPS: the tests
check the LAMMPS engine against it.
"""

from .bending import bending_energy, bending_gradient, bending_hessian, bending_stress, deflections
from .engine import ReferenceShear, ReferenceState, objective

__all__ = ["ReferenceShear", "ReferenceState", "objective", "bending_energy",
           "bending_gradient", "bending_hessian", "bending_stress", "deflections"]
