"""Every unit and sign convention of lmpfiber, written once.

Units are LAMMPS ``lj`` units with the bond stretching modulus ``mu`` (energy/length) and
the lattice spacing ``l0`` as the natural scales; the paper sets mu = 1 and l0 = 1.

* Bond energy (paper Eq. 1): E = mu/2 * sum (l - l0)^2 / l0. LAMMPS ``bond_style harmonic``
  is E = K (r - r0)^2, hence K = mu / (2 l0) and r0 = l0 (:func:`harmonic_k`).
* Bond tension: f = mu (l - l0) / l0, positive in tension (:func:`bond_tension`).
* Simple shear (paper Eq. 2): x is displaced along the shear plane normal; in 2D the tilt is
  ``xy`` over ``Ly``, in 3D ``xz`` over ``Lz`` (:data:`SHEAR_TILT`). Strain gamma = tilt / L,
  measured from the tilt of the undeformed box (:func:`strain_from_tilt`).
* Stress (paper Eq. 3): sigma = -p with p the virial-only LAMMPS pressure tensor
  (:func:`stress_from_pressure`); tension gives sigma > 0.
* Connectivity: z = 2 Nb / N over nodes that carry at least one bond (:func:`connectivity`).
* Angles are in radians in the Python API.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .network import Network

#: Default bond stretching modulus mu (energy per length).
MU = 1.0

#: Shear component per dimension: (tilt keyword, index of displaced axis, index of gradient axis).
SHEAR_TILT: dict[int, tuple[str, int, int]] = {2: ("xy", 0, 1), 3: ("xz", 0, 2)}

#: Voigt order of LAMMPS pressure-tensor components (compute pressure vector order).
VOIGT = ("xx", "yy", "zz", "xy", "xz", "yz")


def harmonic_k(rest_length: np.ndarray | float, mu: float = MU) -> np.ndarray | float:
    """LAMMPS harmonic bond coefficient K = mu / (2 l0), so that K (r-r0)^2 is paper Eq. 1."""
    return mu / (2.0 * np.asarray(rest_length, dtype=float))


def bond_tension(length: np.ndarray, rest_length: np.ndarray, mu: float = MU) -> np.ndarray:
    """Signed bond force magnitude f = mu (l - l0) / l0 (force units), tension positive."""
    return mu * (np.asarray(length) - rest_length) / rest_length


def shear_component(dim: int) -> str:
    """Name of the shear stress component driven by the simple shear: ``"xy"`` or ``"xz"``."""
    return SHEAR_TILT[dim][0]


def strain_from_tilt(tilt: float, tilt0: float, gradient_length: float) -> float:
    """gamma = (tilt - tilt0) / L, with L = Ly (2D) or Lz (3D)."""
    return (tilt - tilt0) / gradient_length


def tilt_from_strain(gamma: float, tilt0: float, gradient_length: float) -> float:
    """Inverse of :func:`strain_from_tilt` (unwrapped tilt, may exceed half the box length)."""
    return tilt0 + gamma * gradient_length


def stress_from_pressure(pressure_voigt: np.ndarray) -> np.ndarray:
    """Cauchy stress sigma = -p (Voigt order xx, yy, zz, xy, xz, yz)."""
    return -np.asarray(pressure_voigt, dtype=float)


def connectivity(n_bonds: int, n_bonded_nodes: int) -> float:
    """Average connectivity z = 2 Nb / N over bonded nodes (0 for an empty network)."""
    return 2.0 * n_bonds / n_bonded_nodes if n_bonded_nodes else 0.0


def crosslink_connectivity(n_bonds: int, n_bonded_nodes: int, n_degree2: int) -> float:
    """Connectivity over crosslinks: z = 2 Nb / N with every degree-2 node contracted (a node
    joining just two bonds is no crosslink; its two bonds count as one), i.e.
    2 (Nb - N2) / (N - N2). The Mikado convention (paper: z ~ 3.4 at rho = 7)."""
    return connectivity(n_bonds - n_degree2, n_bonded_nodes - n_degree2)


#: Calibration of :func:`force_floor` (measured floor / estimate: 0.2-0.5 on triangular W = 20
#: and 200 and Mikado W = 30, docs/notes/short-bonds-2026-12-15.md).
FORCE_FLOOR_FACTOR = 0.3


def force_floor(network: Network, mu: float = MU) -> float:
    """Estimated round-off floor of the force 2-norm (force units), the ``ftol`` of LAMMPS
    ``minimize``: 0.3 eps L sqrt(sum_b (mu / l0_b)^2), each spring's stiffness times the
    rounding eps L of a coordinate in a box of side L. A tolerance below it cannot be met:
    FIRE stalls there (triangular W = 200 at rest: 3.3e-12 against 3.2e-12 estimated; Mikado
    W = 30, l0_min = 4.5e-4: stalls at 5.7e-12 against 5.6e-12)."""
    stiffness = mu / np.asarray(network.rest_lengths, dtype=float)
    scale = float(np.finfo(float).eps) * max(network.box.lengths)
    return FORCE_FLOOR_FACTOR * scale * float(np.sqrt(np.sum(stiffness ** 2)))


#: Default force tolerance (force 2-norm, force units) of a relaxation ...
FTOL = 1e-12
#: ... raised to this multiple of :func:`force_floor` where the floor comes close to it.
FTOL_FLOOR_MARGIN = 4.0


def default_ftol(network: Network, mu: float = MU) -> float:
    """Default ``ftol``: max(1e-12, 4 x :func:`force_floor`). 1e-12 keeps the residual stress
    of floppy states ~1e-13, far below the rigidity threshold; it is met by FIRE up to
    triangular W ~ 55, above which the round-off floor of the force 2-norm approaches it
    (W = 100: floor 8.1e-13) and minimizations near the floor stall (the Newton polish's
    trust region collapses there), so the tolerance follows the floor: W = 100: 3.2e-12,
    W = 200: 1.3e-11."""
    return max(FTOL, FTOL_FLOOR_MARGIN * force_floor(network, mu))
