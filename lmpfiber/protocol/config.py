"""Settings of the paper's per-sample protocol, with its named presets.

The protocol (``docs/protocol.md``): from the relaxed gamma = 0 state, shear step-wise by
``dgamma`` until the first rigid state (|sigma_s| >= ``threshold``), bisect the bracket
``bisections`` times (or place the trials by interpolation, ``search``), then sweep from the
last floppy state to gamma_c + s Dgamma on a log grid; K_c is K at gamma_c+.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_integer, check_range
from ..observables.forces import PSI_REL_TOL

#: Phases of the protocol, in the order they run for each direction.
PHASES = ("bracketing", "bisection", "sweep")
#: Placements of the trials inside the bracket (Protocol.search).
SEARCHES = ("bisection", "interpolated", "fold")


@dataclass(frozen=True)
class Protocol:
    """Settings of :func:`~lmpfiber.protocol.run_sample` and
    :func:`~lmpfiber.protocol.critical_strain` (``docs/protocol.md``). ``Protocol()`` is the
    paper's protocol, :meth:`paper`; :meth:`fast` is a cheaper preview.

    dgamma      bracketing strain step (> 0)
    threshold   rigidity threshold on |sigma_s| (energy/length^dim, mu = 1 units)
    bisections  number of bisection steps (>= 1)
    gamma_max   bracketing gives up beyond |gamma| = gamma_max
    retries     extra ``relax()`` calls for a step that did not converge (>= 0; none for a
                sweep state kept with resolved stress)
    excess_min, excess_max, per_decade  sweep grid Dgamma = gamma - gamma_c (log-spaced)
    psi_tol     relative tolerance of the participation ratio psi
    settle      settled-rigidity factor in (0, 1) (:mod:`lmpfiber.solvers.settle`), None:
                off (every trial converges to the full tolerance)
    settle_rungs  first rung of the settled-rigidity ladder, 10^settle_rungs x the engine's
                force tolerance (>= 2: the test compares two rungs)
    settle_margin  residue margin of the settled-rigidity test and of the resolved stress of
                a kept sweep state (>= 0, :mod:`lmpfiber.solvers.settle`)
    keep_resolved  keep a sweep state that stops short of the force tolerance when its stress
                is resolved (:mod:`.excess_sweep`); False: it is retried and, still
                unconverged, ends the sweep
    search      the definition of gamma_c after the bracketing: ``"bisection"`` (midpoints,
                ``bisections`` of them; the reference), ``"interpolated"`` (:mod:`.search`:
                the same target width dgamma / 2**bisections, in fewer trials near gamma_c)
                or ``"fold"`` (:mod:`.fold_search`: the end of the floppy branch through the
                last floppy bracketing state, by continuation and Newton; central forces)
    """

    dgamma: float = 0.01
    threshold: float = 1e-9
    bisections: int = 20
    gamma_max: float = 2.0
    retries: int = 2
    excess_min: float = 1e-6
    excess_max: float = 1.0
    per_decade: int = 8
    psi_tol: float = PSI_REL_TOL
    settle: float | None = 0.25
    settle_rungs: int = 5
    settle_margin: float = 1000.0
    keep_resolved: bool = True
    search: str = "bisection"

    def __post_init__(self):
        check_range("dgamma", float(self.dgamma), 0.0, lo_open=True)
        check_range("threshold", float(self.threshold), 0.0, lo_open=True)
        check_integer("bisections", self.bisections, 1)
        check_range("gamma_max", float(self.gamma_max), float(self.dgamma))
        check_integer("retries", self.retries, 0)
        check_range("excess_min", float(self.excess_min), 0.0, lo_open=True)
        check_range("excess_max", float(self.excess_max), float(self.excess_min), lo_open=True)
        half_width = self.dgamma / 2 ** (self.bisections + 1)
        if self.excess_min <= half_width:
            raise ParameterError("excess_min", f"must exceed half the final bracket width, "
                                 f"dgamma / 2**(bisections + 1) = {half_width:.3g}, so that "
                                 f"the sweep starts above gamma_c; got {self.excess_min:g}")
        check_integer("per_decade", self.per_decade, 1)
        check_range("psi_tol", float(self.psi_tol), 0.0)
        if self.settle is not None:
            check_range("settle", float(self.settle), 0.0, 1.0, lo_open=True, hi_open=True)
        check_integer("settle_rungs", self.settle_rungs, 2)
        check_range("settle_margin", float(self.settle_margin), 0.0, hi=float("inf"),
                    hi_open=True)
        if not isinstance(self.keep_resolved, bool):
            raise ParameterError("keep_resolved", f"must be True or False, got "
                                                  f"{self.keep_resolved!r}")
        if self.search not in SEARCHES:
            raise ParameterError("search", f"must be one of {', '.join(SEARCHES)}, got "
                                           f"{self.search!r}")

    @classmethod
    def paper(cls) -> "Protocol":
        """The paper's protocol: bracketing steps of 0.01, rigidity threshold 1e-9, 20
        bisections, the sweep from Dgamma = 1e-6 to 1 with 8 points per decade; trials
        declared rigid once their stress has settled (factor 0.25). The defaults."""
        return cls()

    @classmethod
    def fast(cls) -> "Protocol":
        """A cheaper preview: 12 bisections (bracket width 2.4e-6), the sweep from
        Dgamma = 1e-5 with 4 points per decade; otherwise :meth:`paper`."""
        return cls(bisections=12, excess_min=1e-5, per_decade=4)

    @property
    def target_width(self) -> float:
        """Width of the final bracket, dgamma / 2**bisections (strain)."""
        return self.dgamma / 2 ** self.bisections

    def excess_strains(self) -> np.ndarray:
        """Sweep grid Dgamma: log-spaced from excess_min to excess_max (both included), about
        ``per_decade`` points per decade."""
        decades = np.log10(self.excess_max / self.excess_min)
        n = max(1, int(round(self.per_decade * decades)))
        return np.logspace(np.log10(self.excess_min), np.log10(self.excess_max), n + 1)
