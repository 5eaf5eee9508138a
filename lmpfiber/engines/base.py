"""The engine protocol: what holds a network at a strain and relaxes it, and its step record.

An *engine* (the LAMMPS driver :class:`lmpfiber.engines.lammps.LammpsShear` or the scipy
reference :class:`lmpfiber.engines.reference.ReferenceShear`) holds one network at one strain
and relaxes it. Everything built on top (sweeps, bisection) talks to engines only through
:class:`ShearEngine`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any, Protocol

import numpy as np

from ..errors import NonFiniteError, check_range
from ..io.data_codec import data_class
from ..physics.conventions import VOIGT
from ..physics.network import Box, Network


@data_class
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

    A NaN or infinite energy, stress or force norm is a
    :class:`~lmpfiber.errors.NonFiniteError` carrying gamma: no such state reaches a table.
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

    def __post_init__(self):
        values = (self.energy, *self.stress, self.fnorm, self.fmax)
        if not all(math.isfinite(v) for v in values):
            raise NonFiniteError(
                f"relaxation gave a non-finite state: energy {self.energy!r}, stress "
                f"{tuple(self.stress)!r}, force 2-norm {self.fnorm!r} after {self.iterations} "
                f"iterations (stop '{self.stop}'); the network blew up or holds NaN positions",
                gamma=self.gamma, step=self)

    def sigma(self, component: str) -> float:
        """One stress component by name, e.g. ``"xy"``."""
        return self.stress[VOIGT.index(component)]

    def followed_by(self, then: "StepResult", label: str = "then") -> "StepResult":
        """``then`` with this step's iterations, evaluations and stop chain prepended: the
        record of one relaxation continued by another (``label`` names the second)."""
        return replace(then, iterations=self.iterations + then.iterations,
                       evaluations=self.evaluations + then.evaluations,
                       stop=f"{self.stop}; {label}: {then.stop}")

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
