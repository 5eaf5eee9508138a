"""The sweep from gamma_c and the differential modulus K, K_c.

* **Sweep.** From the last floppy configuration, shear step-wise to gamma_c + s Dgamma for
  log-spaced Dgamma (``excess_min`` .. ``excess_max``, ``per_decade`` points per decade),
  s = +1 or -1 the direction; each direction has its own gamma_c. A sweep state that stops
  short of the force tolerance but whose stress is resolved (the shear's sign,
  s sigma_s >= threshold + ``settle_margin`` f / l^(dim-1)) is kept as it is, its row
  ``converged = False`` and ``K`` NaN, and the sweep goes on from it (near a saddle FIRE and
  Newton can crawl above ftol for 1e6 iterations while the stress is known to 4 digits). A
  sweep step that neither converges nor resolves its stress ends that sweep, not the sample;
  so does one that stretches a bond beyond the engine's reach (:data:`SWEEP_ENDS`: half the
  box width, where periodic images are no longer defined, or LAMMPS's ghost-atom shell), as
  a network torn apart at large strain can.
* **K_c = K at gamma_c+** (:func:`critical_modulus`): the one-sided difference between the two
  converged sweep points nearest gamma_c (Dgamma = 1e-6 and 1.33e-6 by default). It uses
  rigid states only, so the small error of gamma_c does not enter; its bias is
  K(Dgamma ~ 1e-6) - K_c ~ (1e-6)^f.
* **Bending sides** (:func:`sides`): through gamma_c - s Dgamma (descending, phase ``below``)
  and on through gamma_c + s Dgamma (ascending, ``above``).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError, LostAtomsError, MinimumImageError
from ..physics.shear import differential_modulus
from .runner import Runner

#: Errors of a sweep step that end the sweep (the states before it stand), not the sample.
SWEEP_ENDS = (ConvergenceError, MinimumImageError, LostAtomsError)


def sweep_from(runner: Runner, direction: int, gamma_c: float, excess: np.ndarray,
               enough: int | None = None) -> tuple[np.ndarray | None, str | None]:
    """From the current state, relax at gamma_c + s Dgamma for every Dgamma of ``excess``,
    stopping once ``enough`` states converged (None: all). Returns the bond tensions at the
    first converged state (gamma_c+) and the error that ended the sweep early, if any."""
    at_critical, converged = None, 0
    for d in excess:
        try:
            step, _ = runner.relaxed(gamma_c + direction * float(d), "sweep", direction,
                                     resolved=True)
        except SWEEP_ENDS as err:
            return at_critical, str(err)
        if step.converged:
            converged += 1
            if at_critical is None:
                at_critical = runner.forces
            if enough is not None and converged >= enough:
                break
    return at_critical, None


def sides(runner: Runner, direction: int, gamma_c: float, excess: np.ndarray) -> None:
    """From the current (gamma = 0) state: shear to gamma_c - s Dgamma for the Dgamma of
    ``excess`` below |gamma_c|, descending (phase ``below``), then on to gamma_c + s Dgamma,
    ascending (``above``); s = ``direction``. K per side."""
    below = excess[excess < abs(gamma_c)][::-1]
    for phase, signed in (("below", -below), ("above", excess)):
        first = len(runner.rows)
        for d in signed:
            runner.relaxed(gamma_c + direction * float(d), phase, direction)
        modulus(runner.rows[first:], runner.component)
        mark_excess(runner.rows[first:], direction, gamma_c)


def modulus(rows: list[dict], component: str) -> tuple[np.ndarray, np.ndarray]:
    """Set K = d sigma_s / d gamma on the converged ones of consecutive ``rows`` (NaN on a
    state kept unconverged, whose stress can be off by ~1 %); return their gamma, sigma_s."""
    used = [r for r in rows if r["converged"]]
    gam = np.array([r["gamma"] for r in used])
    sig = np.array([r[f"sigma_{component}"] for r in used])
    for r in rows:
        r["K"] = float("nan")
    for r, K in zip(used, differential_modulus(gam, sig)):
        r["K"] = float(K)
    return gam, sig


def mark_excess(rows: list[dict], direction: int, gamma_c: float) -> None:
    """gamma_c and excess = direction (gamma - gamma_c): > 0 on the rigid side."""
    for r in rows:
        r["gamma_c"] = gamma_c
        r["excess"] = direction * (r["gamma"] - gamma_c)


def critical_modulus(gamma: np.ndarray, sigma: np.ndarray) -> float:
    """K at gamma_c+ from a sweep that starts just above gamma_c (gamma ordered away from it):
    ``differential_modulus(gamma, sigma)[0]``, the one-sided difference between the first two
    points. NaN for fewer than two points."""
    return float(differential_modulus(gamma, sigma)[0]) if len(gamma) else float("nan")


