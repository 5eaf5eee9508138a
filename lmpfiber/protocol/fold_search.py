"""gamma_c as the fold of the floppy branch (``Protocol(search="fold")``).

The bracketing is the protocol's (:func:`.search.bracket`). From its last floppy state the
floppy branch is followed to its end by :func:`lmpfiber.solvers.find_fold`: continuation on the
manifold of states with every bond at rest length with minimum-norm tangents and Gauss-Newton
corrections, then Newton on the bordered fold system. gamma_c is the fold strain gamma*; the
self-stress there gives the tensions and K_c just above it. The fold state is relaxed by the
engine as a row of phase ``fold`` (its CPU includes the fold search's), and the sweep starts
from it. ``CriticalStrain.fold`` keeps what the fold says: gamma*, the threshold strain
gamma* + s threshold / K_c (where the bisection's gamma_c lies, up to its bracket), K_c from
the self-stress, prestress stability, residuals and the continuation's cost.

The bisection stays the reference definition: near gamma_c the relaxed state of a trial
depends on the minimizer's path, the fold on the branch the bracketing state is on
(``docs/notes/fold-continuation-2026-12-21.md``).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..physics.shear import strained_box
from ..solvers.critical_state import Fold, find_fold
from .runner import Runner
from .search import Bracket


def placed_state(engine: Any, positions: np.ndarray, gamma: float) -> Any:
    """A state of ``engine`` (of its own ``save_state`` type: positions, strain and, for
    LAMMPS, the tilt) with ``positions`` (N, dim) at strain ``gamma``, wrapped into the box."""
    state = engine.save_state()
    box = strained_box(engine.network.box, gamma)
    changes = {"positions": box.wrap(positions), "gamma": float(gamma)}
    if "tilt" in {f.name for f in dataclasses.fields(state)}:
        changes["tilt"] = box.shear_tilt
    return dataclasses.replace(state, **changes)


def fold_summary(fold: Fold, threshold: float, direction: int, cpu: float) -> dict[str, Any]:
    """The record's ``fold`` entry of one direction (strains signed, K_c in mu/l0 units)."""
    return {"gamma_fold": fold.gamma, "gamma_threshold": fold.threshold_strain(threshold,
                                                                              direction),
            "K_fold": fold.modulus, "stable": fold.stable, "residual": fold.residual,
            "imbalance": fold.imbalance, "handover": fold.handover, "steps": fold.steps,
            "newton": fold.newton, "factorizations": fold.factorizations, "cpu_seconds": cpu}


def refine_fold(runner: Runner, b: Bracket) -> dict[str, Any]:
    """Find the fold from the bracket's floppy state, relax the fold state in the engine
    (row of phase ``fold``) and make it the bracket's floppy state and ends; returns
    :func:`fold_summary`."""
    if float(runner.engine.kappa) != 0:
        raise ParameterError("search", "'fold' needs a central-force engine (kappa = 0): the "
                             "floppy manifold has no bending; got kappa = "
                             f"{runner.engine.kappa!r}")
    t0, c0 = time.perf_counter(), time.process_time()
    start = b.floppy
    runner.engine.restore_state(start)
    fold = find_fold(runner.network, runner.engine.positions(), b.lo, b.direction,
                     mu=runner.mu, excess=runner.p.excess_min)
    spent = (time.perf_counter() - t0, time.process_time() - c0)
    guess = placed_state(runner.engine, fold.x, fold.gamma)
    runner.relaxed(fold.gamma, "fold", b.direction, guess=guess, spent=spent)
    b.floppy, b.lo, b.hi = guess, fold.gamma, fold.gamma
    return fold_summary(fold, runner.p.threshold, b.direction, spent[1])
