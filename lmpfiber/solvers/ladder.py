"""The FIRE -> Newton tolerance ladder: one relaxation strategy, specified here.

A *style* (a LAMMPS min style, FIRE by default) and the trust-region Newton of
:func:`lmpfiber.solvers.polish_bonds` take turns on one relaxation, towards the force 2-norm
tolerance ``ftol`` (force units), through a ladder of tolerances (*rungs*):

1. The style relaxes towards the first rung, ``max(ftol, handover_ftol)``, with no iteration
   budget: Newton steps from far above a minimum can cross into another basin.
2. A Newton *attempt* (at most ``cap`` iterations, towards ``ftol / 2``: the round-off gap
   between the numpy and the LAMMPS force norm) starts from the style's state; the backend then
   re-evaluates the state, and its own force 2-norm decides.
3. The relaxation ends when the force 2-norm is <= ftol, when ``maxiter`` iterations are
   spent, or when the style stops at the last rung (``ftol``) for another reason than its
   budget.
4. Each failed attempt triples the next one's cap: ``first_cap``, 3 ``first_cap``, ...,
   at most ``max_cap``.
5. After the first attempt the style runs at most ``style_budget`` iterations between
   attempts while the last attempt lowered the energy more than the style's run before it
   and more than the energy's round-off (N_b eps |E|); otherwise ``style_budget`` x cap /
   ``first_cap`` (:meth:`NewtonLadder.budget`). Near gamma_c Newton descends the narrow
   valley that FIRE crawls through, and larger budgets go unused.
6. Once the style or an attempt reaches the rung, the rung tightens tenfold, and on past
   every rung the state already meets, ending exactly at ftol (:func:`next_rung`).
7. An attempt that lowered E by less than ``gain`` x |E| has *stalled*: until the next
   attempt, a style run that reaches its rung in fewer than ``style_budget`` iterations is
   followed by the next rung, not by an attempt.
8. An attempt that follows such a fast style run ends early once, at the pace of its last
   iterations, the rest of its cap would lower E by less than ``gain`` x |E| while the force
   norm has not reached a new low (``stall`` of :func:`lmpfiber.solvers.newton_polish`).
   After a budget-limited style run attempts run to their caps: there long attempts are how
   the ladder leaves saddle plateaus.

The measurements behind each rule are in ``docs/notes/`` and ``docs/relaxation.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import check_integer, check_range


class LadderBackend(Protocol):
    """What the ladder drives: an engine's style runs, Newton attempts and energy."""

    #: name of the style, for the stop chain (e.g. ``"fire"``)
    style: str
    #: number of bonds (the energy's round-off is N_b eps |E|)
    n_bonds: int

    def descend(self, ftol: float, maxiter: int) -> dict:
        """Run the style towards force 2-norm ``ftol`` for at most ``maxiter`` iterations;
        summary dict: stop, iterations, evaluations, fnorm, fmax."""

    def newton(self, ftol: float, maxiter: int, stall: float | None) -> dict:
        """One Newton attempt towards ``ftol``, then the backend's own re-evaluation;
        dict: stop, iterations, evaluations, fnorm, fmax."""

    def energy(self) -> float:
        """Energy of the current state (energy units)."""


def next_rung(rung: float, ftol: float, fnorm: float) -> float:
    """The rung after ``rung``: 10x tighter, and on past every rung the state's force 2-norm
    ``fnorm`` already meets (exactly ``ftol`` at the end). A rung already met would give the
    style nothing to do before the next, longer attempt."""
    while True:
        rung = ftol if 0.1 * rung < 1.01 * ftol else 0.1 * rung
        if rung <= ftol or fnorm > rung:
            return rung


@dataclass(frozen=True)
class NewtonLadder:
    """Settings of the FIRE -> Newton ladder (module docstring: the specification).

    handover_ftol  force 2-norm of the first rung, where the style first hands over to
                   Newton (force units)
    first_cap      iteration cap of a relaxation's first Newton attempt
    max_cap        largest attempt cap
    style_budget   style iterations between attempts while Newton out-descends the style
    gain           relative energy gain below which an attempt has stalled
    """

    handover_ftol: float = 1e-7
    first_cap: int = 20
    max_cap: int = 2000
    style_budget: int = 500
    gain: float = 1e-3

    def __post_init__(self):
        check_range("handover_ftol", self.handover_ftol, 0.0, None, lo_open=True)
        for name in ("first_cap", "max_cap", "style_budget"):
            check_integer(name, getattr(self, name), 1)
        check_range("gain", self.gain, 0.0, 1.0, lo_open=True, hi_open=True)

    def budget(self, cap: int, style_drop: float, newton_drop: float, noise: float) -> int:
        """Style iterations before the next attempt of cap ``cap`` (rule 5): style_budget
        while the last attempt lowered E (``newton_drop``) more than the budgeted style run
        before it (``style_drop``) and more than the round-off ``noise``, else
        style_budget x cap / first_cap."""
        first = min(self.first_cap, self.max_cap)
        fast = newton_drop > max(style_drop, noise)
        return self.style_budget if fast else self.style_budget * cap // first

    def relax(self, backend: LadderBackend, ftol: float, maxiter: int) -> dict:
        """Relax ``backend`` to force 2-norm ``ftol`` in at most ``maxiter`` iterations;
        summary dict (stop: the chain of every run and attempt, '; '-separated)."""
        stops: list[str] = []
        info = {"iterations": 0, "evaluations": 0}
        rung, failed = max(ftol, self.handover_ftol), 0
        style_drop, newton_drop, noise = 1.0, 0.0, 0.0  # of the last style run and attempt
        energy = None  # E before this style run, after the last attempt (none before the first)
        stalled = False  # did the last attempt lower E by less than gain x |E|?
        while True:
            cap = min(min(self.first_cap, self.max_cap) * 3 ** failed, self.max_cap)
            left = maxiter - info["iterations"]
            budget = left if failed == 0 else min(left, self.budget(cap, style_drop,
                                                                    newton_drop, noise))
            last = rung <= ftol
            run = backend.descend(rung, budget)
            stops.append(f"{backend.style} to {rung:g}: {run['stop']}")
            info = _added(info, run)
            spent = run["stop"].startswith("max iterations")
            if info["fnorm"] <= ftol or info["iterations"] >= maxiter or (last and not spent):
                break
            fast = not spent and run["iterations"] < self.style_budget
            if stalled and fast:
                rung = next_rung(rung, ftol, info["fnorm"])  # the style is fast: no attempt
                continue
            relaxed = backend.energy()
            attempt = backend.newton(0.5 * ftol, cap, self.gain if fast else None)
            stops.append(f"newton ({attempt['iterations']} it): {attempt['stop']}")
            info = _added(info, attempt)
            if info["fnorm"] <= ftol:
                break
            attempted = backend.energy()
            stalled = relaxed - attempted < self.gain * abs(relaxed)
            if energy is not None:  # the first run, unbudgeted, is not compared
                style_drop, newton_drop = energy - relaxed, relaxed - attempted
                noise = backend.n_bonds * np.finfo(float).eps * abs(relaxed)
            energy, failed = attempted, failed + 1
            if not spent or info["fnorm"] <= rung:
                rung = next_rung(rung, ftol, info["fnorm"])
        info["stop"] = "; ".join(stops)
        return info


def _added(counts: dict, run: dict) -> dict:
    """``run``'s summary with the iterations and evaluations of ``counts`` added."""
    return {**run, "iterations": counts["iterations"] + run["iterations"],
            "evaluations": counts["evaluations"] + run["evaluations"]}
