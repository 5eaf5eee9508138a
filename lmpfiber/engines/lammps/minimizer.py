"""Validated minimizer settings for the LAMMPS engine (importable without LAMMPS)."""

from __future__ import annotations

from dataclasses import dataclass

from ...physics.conventions import MU, default_ftol
from ...errors import ParameterError, check_range
from ...physics.network import Network
from ...solvers.ladder import NewtonLadder

MIN_STYLES = ("fire", "cg", "sd")
#: ``Minimizer.polish`` choices: a LAMMPS min style, or the FIRE -> Newton ladder.
POLISH_STYLES = MIN_STYLES + ("newton",)
LINE_SEARCHES = ("quadratic", "backtrack", "forcezero")


@dataclass(frozen=True)
class Minimizer:
    """How each strain step is relaxed (LAMMPS ``minimize``).

    style    ``fire`` (default), ``cg`` or ``sd``
    ftol     stop when the 2-norm of the global force vector is below ftol (force units);
             None (default): :func:`lmpfiber.physics.conventions.default_ftol` of the network,
             1e-12 (floppy residual stress ~1e-13) or 4 x its round-off floor if larger
    etol     relative energy tolerance; 0 disables it so that only ftol decides
    maxiter  iteration cap per step; ``maxeval`` force-evaluation cap per step
    line     line search of cg/sd (``min_modify line``)
    dt       FIRE initial timestep (lj time); None picks 0.05 sqrt(m l0_min / mu), stable for
             the stiffest bond (FIRE grows it up to 10 dt)
    polish   when a cg/sd run stops before ftol (e.g. "linesearch alpha is zero"), continue
             with this style (``fire``) from where it stopped; None disables.
             ``"newton"``: relax by the FIRE -> Newton tolerance ladder ``ladder``
             (:class:`lmpfiber.solvers.ladder.NewtonLadder`: ``style`` and the exact
             trust-region Newton of :func:`lmpfiber.solvers.polish_bonds` take turns; LAMMPS
             re-evaluates every Newton state and its own force 2-norm decides). Central
             forces only (the engine refuses kappa > 0).
    ladder   settings of the Newton ladder (used when polish is ``"newton"``)
    """

    style: str = "fire"
    ftol: float | None = None
    etol: float = 0.0
    maxiter: int = 1_000_000
    maxeval: int = 10_000_000
    line: str = "quadratic"
    dt: float | None = None
    polish: str | None = "fire"
    ladder: NewtonLadder = NewtonLadder()

    def __post_init__(self):
        if self.style not in MIN_STYLES:
            raise ParameterError("style", f"unknown minimizer {self.style!r}; choose from {MIN_STYLES}")
        if self.polish is not None and self.polish not in POLISH_STYLES:
            raise ParameterError("polish", f"unknown polish {self.polish!r}; choose from "
                                           f"{POLISH_STYLES} or None")
        if self.line not in LINE_SEARCHES:
            raise ParameterError("line", f"unknown line search {self.line!r}; choose from {LINE_SEARCHES}")
        if self.ftol is not None:
            check_range("ftol", self.ftol, 0.0, None, lo_open=True)
        check_range("etol", self.etol, 0.0, 1.0, hi_open=True)
        check_range("maxiter", self.maxiter, 1, None)
        check_range("maxeval", self.maxeval, 1, None)
        if not isinstance(self.ladder, NewtonLadder):
            raise ParameterError("ladder", f"must be a NewtonLadder, got {self.ladder!r}")
        if self.dt is not None:
            check_range("dt", self.dt, 0.0, None, lo_open=True)

    def tolerance(self, network: Network, mu: float = MU) -> float:
        """The force 2-norm tolerance used on ``network`` (force units): ``ftol``, or the
        network's :func:`~lmpfiber.physics.conventions.default_ftol` when ftol is None."""
        return default_ftol(network, mu) if self.ftol is None else float(self.ftol)

    def timestep(self, shortest_bond: float, mu: float) -> float:
        """FIRE start timestep for a network whose shortest rest length is ``shortest_bond``."""
        return self.dt if self.dt is not None else 0.05 * (shortest_bond / mu) ** 0.5
