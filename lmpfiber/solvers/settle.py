"""Settled rigidity: declare a trial rigid once its stress has settled, before it converges.

Near gamma_c a rigid state takes ~1e6 FIRE iterations to converge, nearly all of them spent
after its stress has settled (a slow descent across a nearly flat saddle plateau). A trial is
therefore relaxed along a ladder of tolerances 10^k x the engine's (k = ``rungs`` .. 1) and
declared rigid as soon as, at a converged rung with force 2-norm f:

* its stress is *resolved*: the shear's sign and s sigma_s >= threshold + margin f / l^(dim-1)
  (the caller's ``resolved``; l the mean rest length, margin 1000: an unfinished state near
  gamma_c can carry ~30 f / l^(dim-1) that a full relaxation removes), and
* the last decade of force (rungs whose force norm fell by less than :data:`DECADE` x are not
  compared) changed sigma_s by at most ``factor`` (|sigma_s| - threshold): if later changes
  shrink at least geometrically (ratio <= 1/2 per decade), sigma_s stays above the threshold.

A converging floppy state's residual stress falls ~10x per decade and fails the change test;
a residue that stays put fails the margin: floppy states always converge to the full
tolerance. Measured agreement with full convergence:
``docs/notes/settled-rigidity-2026-12-15.md``.
"""

from __future__ import annotations

from typing import Any, Callable

#: Two rungs are compared only if the force norm fell by at least this factor between them.
DECADE = 0.3


def settle(relax: Callable[[float], Any], *, rungs: int, factor: float, threshold: float,
           sigma: Callable[[Any], float], resolved: Callable[[Any], bool]
           ) -> tuple[Any, bool, int]:
    """The settled-rigidity ladder: ``relax(loosen)`` relaxes from the current state to
    ``loosen`` x the engine's tolerance and returns a step record (its first call may shear
    first); ``sigma(step)`` is its driven shear stress and ``resolved(step)`` the margin test.
    Returns (step of the last rung, True if declared rigid, relaxations run)."""
    step, previous = None, None  # previous: (sigma_s, fnorm) of the last compared rung
    runs = 0
    for k in range(rungs, 0, -1):
        loosen = 10.0 ** k
        more = relax(loosen)
        step = more if step is None else step.followed_by(more, f"rung {loosen:g}")
        runs += 1
        if not more.converged:
            return step, False, runs
        s = sigma(step)
        if previous is not None:
            if step.fnorm > DECADE * previous[1]:
                continue
            if resolved(step) and abs(s - previous[0]) <= factor * (abs(s) - threshold):
                return step, True, runs
        previous = (s, step.fnorm)
    return step, False, runs
