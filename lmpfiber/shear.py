"""Engine-independent quasi-static shear: the step record, the engine protocol, sweeps and K.

An *engine* (the LAMMPS driver :class:`lmpfiber.lammps.LammpsShear` or the scipy reference
:class:`lmpfiber.reference.ReferenceShear`) holds one network at one strain and relaxes it.
Everything built on top (sweeps, bisection) talks to engines only through :class:`ShearEngine`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Iterable, Protocol

import numpy as np
import pandas as pd

from .conventions import VOIGT, shear_component
from .errors import check_range
from .network import Box, Network


@dataclass(frozen=True)
class StepResult:
    """State after one relaxation at strain ``gamma``.

    energy      total elastic energy (energy units, not per node)
    stress      Cauchy stress sigma = -p_virial, Voigt order xx, yy, zz, xy, xz, yz
                (energy / length^dim); components absent in 2D are 0
    iterations  minimizer iterations; ``evaluations`` force/energy evaluations
    fnorm       2-norm of the final global force vector; ``fmax`` its largest component
    stop        the minimizer's stop criterion, as reported by it
    converged   True when the force tolerance (or the energy tolerance, if set) was met
    """

    gamma: float
    energy: float
    stress: tuple[float, float, float, float, float, float]
    iterations: int
    evaluations: int
    fnorm: float
    fmax: float
    stop: str
    converged: bool

    def sigma(self, component: str) -> float:
        """One stress component by name, e.g. ``"xy"``."""
        return self.stress[VOIGT.index(component)]

    def as_row(self) -> dict[str, Any]:
        row = asdict(self)
        stress = row.pop("stress")
        row.update({f"sigma_{c}": s for c, s in zip(VOIGT, stress)})
        return row


class ShearEngine(Protocol):
    """What an engine offers: a network held at a strain, relaxed on request."""

    network: Network
    #: bond stretching modulus (energy/length) and bending rigidity (energy x length)
    mu: float
    kappa: float

    @property
    def gamma(self) -> float: ...

    @property
    def box(self) -> Box:
        """The periodic box at the current strain."""

    def relax(self, loosen: float = 1.0) -> StepResult:
        """Minimize at the current strain, to ``loosen`` (>= 1) times the engine's force
        tolerance (``StepResult.converged`` refers to that loosened tolerance)."""

    def step_to(self, gamma: float, loosen: float = 1.0) -> StepResult:
        """Affine simple shear from the current strain to ``gamma``, then :meth:`relax`."""

    def positions(self) -> np.ndarray:
        """Current node positions, shape (N, dim), in network node order."""

    def save_state(self) -> Any:
        """Opaque snapshot (positions and strain) for :meth:`restore_state`."""

    def restore_state(self, state: Any) -> None:
        """Return to a snapshot taken by :meth:`save_state`, without re-shearing."""


def check_loosen(loosen: float) -> float:
    """Validated tolerance factor of :meth:`ShearEngine.relax` (finite, >= 1)."""
    return check_range("loosen", float(loosen), 1.0, float("inf"), hi_open=True)


def differential_modulus(gamma: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """K = d sigma / d gamma at every strain of a sweep.

    Scheme: second-order central differences on the (possibly non-uniform) strain grid
    (``numpy.gradient``), one-sided first-order differences at the two ends. NaN for fewer
    than two points.
    """
    gamma = np.asarray(gamma, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    if len(gamma) < 2:
        return np.full(len(gamma), np.nan)
    return np.gradient(sigma, gamma, edge_order=1)


def sweep(engine: ShearEngine, gammas: Iterable[float], *, relax_first: bool = True,
          progress: Any = None) -> pd.DataFrame:
    """Quasi-static shear through ``gammas`` (in the order given); one table row per step.

    Columns: gamma, energy, sigma_xx ... sigma_yz, K (shear component of the engine's
    dimension, see :func:`differential_modulus`), iterations, evaluations, fnorm, fmax, stop,
    converged. When ``relax_first`` the starting strain is relaxed and recorded first.
    """
    rows = []
    if relax_first:
        rows.append(engine.relax().as_row())
    for g in gammas:
        rows.append(engine.step_to(float(g)).as_row())
        if progress is not None:
            progress(rows[-1])
    table = pd.DataFrame(rows)
    comp = shear_component(engine.network.dim)
    table.insert(table.columns.get_loc("iterations"), "K",
                 differential_modulus(table["gamma"].to_numpy(), table[f"sigma_{comp}"].to_numpy()))
    return table


def strain_grid(gamma_max: float, dgamma: float) -> np.ndarray:
    """Uniform strain steps dgamma, 2 dgamma, ... up to gamma_max (sign of gamma_max kept)."""
    n = int(np.floor(abs(gamma_max) / dgamma + 1e-9))
    return np.sign(gamma_max) * dgamma * np.arange(1, n + 1)
