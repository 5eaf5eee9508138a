"""Where gamma_c is: bracketing by steps of ``dgamma``, then bisection or interpolated trials.

* **Bracketing.** From the relaxed gamma = 0 state, step-wise shear by ``dgamma`` (sign =
  direction) until the first rigid state gamma_R; the step before is gamma_F.
* **Bisection.** ``bisections`` times: restore the last floppy configuration (positions and
  tilt), shear it to the bracket midpoint, relax, classify, halve the bracket. gamma_c is the
  midpoint of the final bracket [gamma_lo, gamma_hi] (gamma_lo floppy, gamma_hi rigid), of
  width ``dgamma / 2**bisections``. A trial that does not converge (after the retries) ends
  the bisection early: gamma_c is then the midpoint of the bracket reached.
* **Interpolated search** (``search="interpolated"``). The same bracket, trials and rigidity
  test, but a trial is placed where the rigid branch is predicted to cross the threshold:
  just above gamma_c the stress is smooth and nearly linear, sigma_s ~ K_c (gamma - gamma_c)
  (K_c finite, the paper's Fig. 2), so interpolating the rigid trials nearest the bracket
  predicts the crossing gamma*, and the trials go to gamma* -/+ half the target width
  (:func:`interpolated_trial`). Safeguards keep it within the bisection's halving schedule:
  the target width is reached in at most 2 ``bisections`` trials.

The threshold biases gamma_c by about threshold / K_c towards the rigid side (1e-7 for the
defaults and K_c ~ 0.01).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConvergenceError, ParameterError
from .runner import Runner


@dataclass
class Bracket:
    """The bracket of gamma_c in one direction (signed strains).

    lo, hi      floppy and rigid ends; ``floppy`` the engine state saved at lo
    branch      (u, s sigma_s) of the rigid states found, u = s gamma (s the direction)
    floppy_max  largest |sigma_s| of the states classified floppy
    bisections  trials done after bracketing; ``stop`` the error that ended them early
    """

    direction: int
    lo: float
    hi: float
    floppy: Any
    branch: list[tuple[float, float]] = field(default_factory=list)
    floppy_max: float = 0.0
    bisections: int = 0
    stop: str | None = None

    @property
    def gamma_c(self) -> float:
        """Midpoint of the bracket."""
        return 0.5 * (self.lo + self.hi)


def bracket(runner: Runner, direction: int) -> Bracket:
    """Shear from the current (gamma = 0) state in steps of ``dgamma`` until the first rigid
    state; :class:`ParameterError` beyond ``gamma_max``."""
    p, engine = runner.p, runner.engine
    floppy, lo, floppy_max, k = engine.save_state(), engine.gamma, 0.0, 0
    while True:
        k += 1
        gamma = direction * k * p.dgamma
        if abs(gamma) > p.gamma_max + 1e-12:
            raise ParameterError("gamma_max", f"no rigid state found up to |gamma| = "
                                              f"{p.gamma_max:g} (direction {direction:+d})")
        step, rigid = runner.relaxed(gamma, "bracketing", direction, settle=True)
        if rigid:
            return Bracket(direction, lo, gamma, floppy,
                           [(direction * gamma, direction * runner.sigma(step))], floppy_max)
        floppy_max = max(floppy_max, abs(runner.sigma(step)))
        floppy, lo = engine.save_state(), gamma


def refine(runner: Runner, b: Bracket) -> None:
    """Narrow ``b`` by the protocol's trials (bisection or interpolated), each relaxed from
    the last floppy state; a trial that does not converge ends them (``b.stop``)."""
    p, s = runner.p, b.direction
    interpolated = p.search == "interpolated"
    width0 = abs(b.hi - b.lo)
    for n in range(2 * p.bisections if interpolated else p.bisections):
        if interpolated:
            lo, hi = b.lo, b.hi
            if abs(hi - lo) <= p.target_width + 4 * np.spacing(max(abs(lo), abs(hi))):
                break
            # behind the schedule width_n <= width_0 / 2**(n // 2): a midpoint keeps it,
            # so 2 bisections trials reach the target width
            stalled = abs(hi - lo) > width0 / 2 ** ((n + 1) // 2)
            mid = s * interpolated_trial(s * lo, s * hi, b.branch, p.threshold,
                                         p.target_width, stalled)
        else:
            mid = 0.5 * (b.lo + b.hi)
        runner.engine.restore_state(b.floppy)
        try:
            step, rigid = runner.relaxed(mid, "bisection", s, settle=True)
        except ConvergenceError as err:  # the bracket so far stands, wider than asked
            b.stop = str(err)
            break
        b.bisections += 1
        if rigid:
            b.hi = mid
            b.branch.append((s * mid, s * runner.sigma(step)))
        else:
            b.floppy_max = max(b.floppy_max, abs(runner.sigma(step)))
            b.floppy, b.lo = runner.engine.save_state(), mid


def interpolated_trial(lo: float, hi: float, rigid: list[tuple[float, float]],
                       threshold: float, target: float, stalled: bool = False) -> float:
    """Next trial strain of the interpolated bisection (module docstring), in strain
    u = s gamma along the shear (lo < hi: floppy and rigid ends of the bracket).

    ``rigid``: (u, s sigma_s) of the rigid states found (hi among them). u* is where
    s sigma_s = ``threshold`` by inverse quadratic interpolation u(s sigma_s) through the
    three rigid states nearest the bracket (the secant through two while only two are known,
    or when the three are not increasing); the trial is u* - target/2 while lo is not yet
    within target/4 of it, else u* + target/2. The midpoint instead when ``stalled`` (behind
    the caller's halving schedule), with fewer than two rigid states, a stress that does not
    increase with u, or a trial not inside (lo + target/4, hi - target/4).
    """
    mid = 0.5 * (lo + hi)
    nearest = sorted(rigid)[:3]
    if stalled or len(nearest) < 2:
        return mid
    u, f = np.array(nearest).T
    if len(u) == 3 and not np.all(np.diff(f) > 0):
        u, f = u[:2], f[:2]
    if not f[1] > f[0]:
        return mid
    # Lagrange form of u(f) through the points, at f = threshold (the secant for two)
    star = sum(u[i] * np.prod([(threshold - f[j]) / (f[i] - f[j])
                               for j in range(len(u)) if j != i]) for i in range(len(u)))
    trial = star - 0.5 * target if star - 0.5 * target - lo > 0.25 * target \
        else star + 0.5 * target
    return float(trial) if lo + 0.25 * target < trial < hi - 0.25 * target else mid
