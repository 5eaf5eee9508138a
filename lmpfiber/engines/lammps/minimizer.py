"""Validated minimizer settings for the LAMMPS engine (importable without LAMMPS)."""

from __future__ import annotations

from dataclasses import dataclass

from ...physics.conventions import MU, default_ftol
from ...errors import ParameterError, check_integer, check_range
from ...physics.network import Network

MIN_STYLES = ("fire", "cg", "sd")
#: ``Minimizer.polish`` choices: a LAMMPS min style, or the reference trust-region Newton.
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
             ``"newton"``: run ``style`` only to ``newton_ftol``, then the exact trust-region
             Newton of :func:`lmpfiber.solvers.polish_bonds` (sparse bond Hessian) on the
             gathered positions towards ftol; LAMMPS then re-evaluates the polished state
             and its own force 2-norm decides convergence. If it is still above ftol,
             ``style`` continues from there to a 10x smaller tolerance and Newton tries
             again (a ladder ending with ``style`` at ftol). Central forces only (the engine
             refuses kappa > 0).
    newton_ftol     force 2-norm (force units) of the first rung, where ``style`` first hands
                    over to Newton
    newton_first    iteration cap of the first Newton attempt of a minimization; each failed
                    attempt triples the next one's, all capped by newton_maxiter. States in
                    the quadratic basin (floppy, sweep) converge within it; near gamma_c a
                    Newton iteration costs as much as ~50-80 FIRE ones (W = 100, qdldl
                    factorization; ~300 with the earlier LU), so attempts made far from the
                    basin stay short
    newton_maxiter  iteration cap of the later attempts (2000: near gamma_c at W = 100 a
                    valley that FIRE crawls through for 1e5 iterations takes Newton 500-2000;
                    20 left FIRE stalling for 1e6 iterations at W = 50). An attempt (with
                    a cap of 100 or more) after a ``style`` run that reached its rung in
                    fewer than newton_after iterations ends earlier once, at the pace of
                    its last 50 iterations, the rest of its cap would lower the energy by
                    less than 1e-3 of it and the force norm has not reached a new low in
                    them (``stall`` of
                    :func:`lmpfiber.solvers.newton_polish`; W = 100: such an attempt ran
                    2000 iterations, 38 s, for 2e-6 of E). After a budget-limited run the
                    attempts run to their caps: long attempts are how the ladder leaves
                    saddle plateaus (W = 50: attempts cut there alternated with FIRE for
                    45k iterations before one found the way down)
    newton_after    ``style`` iterations between Newton attempts, at every rung after the
                    first attempt: a stalled ``style`` hands back to Newton instead of running
                    to maxiter. The budget grows with the attempt cap (newton_after x cap /
                    newton_first: 1.5k, 4.5k, 13.5k, 40.5k, 50k) unless the last Newton
                    attempt lowered the energy more than the budgeted ``style`` run before it,
                    beyond round-off (near gamma_c Newton descends the valley and grown
                    budgets went unused).
                    500: the four dearest trials of a W = 100 direction 1.9x faster than with
                    2000 (200, 1000 and 8000 slower), W = 20-50 samples as fast;
                    ``benchmarks/results/near_critical.md``, sessions 9-11. The first
                    ``style`` run reaches newton_ftol unbudgeted. After an attempt that
                    lowered the energy by less than 1e-3 of it, a ``style`` run that
                    reaches its rung in fewer than newton_after iterations is followed by
                    the next rung, not by an attempt (near gamma_c, attempts on states that
                    FIRE converges in a few hundred iterations ran to their caps)
    """

    style: str = "fire"
    ftol: float | None = None
    etol: float = 0.0
    maxiter: int = 1_000_000
    maxeval: int = 10_000_000
    line: str = "quadratic"
    dt: float | None = None
    polish: str | None = "fire"
    newton_ftol: float = 1e-7
    newton_first: int = 20
    newton_maxiter: int = 2000
    newton_after: int = 500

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
        check_range("newton_ftol", self.newton_ftol, 0.0, None, lo_open=True)
        for name in ("newton_first", "newton_maxiter", "newton_after"):
            check_integer(name, getattr(self, name), 1)
        if self.dt is not None:
            check_range("dt", self.dt, 0.0, None, lo_open=True)

    def tolerance(self, network: Network, mu: float = MU) -> float:
        """The force 2-norm tolerance used on ``network`` (force units): ``ftol``, or the
        network's :func:`~lmpfiber.physics.conventions.default_ftol` when ftol is None."""
        return default_ftol(network, mu) if self.ftol is None else float(self.ftol)

    def timestep(self, shortest_bond: float, mu: float) -> float:
        """FIRE start timestep for a network whose shortest rest length is ``shortest_bond``."""
        return self.dt if self.dt is not None else 0.05 * (shortest_bond / mu) ** 0.5
