"""What the protocol measured: per direction (:class:`CriticalStrain`), per sample
(:class:`SampleRun`) and per bending sample (:class:`BendingRun`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class CriticalStrain:
    """Result of one direction: critical strain, bracket, K_c and the cost.

    direction       +1 (positive shear) or -1
    gamma_c         midpoint of the final bracket (signed strain)
    gamma_lo        floppy end of the final bracket; ``gamma_hi`` its rigid end
    width           |gamma_hi - gamma_lo|
    K_c             K at gamma_c+ (:func:`~lmpfiber.protocol.excess_sweep.critical_modulus`), mu/l0 units (energy/length^dim)
    minimizations   minimizer runs spent finding gamma_c (bracketing + bisection, retries
                    included); ``iterations`` their minimizer iterations
    floppy_sigma_max  largest |sigma_s| of the states classified floppy (minimizer residue,
                    or a state just above gamma_c whose stress is still below the threshold)
    seconds         wall time per phase (bracketing, bisection, sweep): the sum of its
                    states' ``seconds`` and of its failed steps' (those replayed from a
                    journal included)
    cpu_seconds     the same for the process (CPU) time; NaN when a replayed journal
                    predates it
    sweep_stop      None if the sweep reached excess_max; else the message of the
                    ConvergenceError that ended it (its rows so far are kept; K_c is NaN with fewer than two converged
                    points)
    bisections      bisection trials done: the protocol's (search "interpolated": as many as
                    the target width took, at most twice that), or fewer when one failed
    bisection_stop  None, or the message of the ConvergenceError of the trial that ended the
                    bisection early
                    (gamma_c, bracket and width are those of the steps done)
    search          the definition of gamma_c used: the protocol's ``search`` (bisection,
                    interpolated: the bracket's midpoint; fold: the fold strain gamma*, with
                    gamma_lo = gamma_hi = gamma*)
    fold            search "fold": what the fold says
                    (:func:`~lmpfiber.protocol.fold_search.fold_summary`: gamma_fold,
                    gamma_threshold, K_fold, stable, residuals, cost); where the
                    fold search did not converge {"error": message} and search "bisection"
                    (the bisection found gamma_c); else None
    """

    direction: int
    gamma_c: float
    gamma_lo: float
    gamma_hi: float
    width: float
    K_c: float
    minimizations: int
    iterations: int
    bisections: int
    floppy_sigma_max: float
    # timings do not enter equality: a rerun or resumed run gives an equal result
    seconds: dict[str, float] = field(default_factory=dict, compare=False)
    cpu_seconds: dict[str, float] = field(default_factory=dict, compare=False)
    sweep_stop: str | None = None
    bisection_stop: str | None = None
    search: str = "bisection"
    fold: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SampleRun:
    """Everything :func:`~lmpfiber.protocol.run_sample` measured.

    table       one row per relaxed state (columns: see :func:`~lmpfiber.protocol.run_sample`)
    critical    the :class:`CriticalStrain` of each direction, keyed +1 and -1
    histograms  per direction, (edges, density) of f/<|f|> at the first sweep point (gamma_c+);
                no entry for a direction whose sweep stopped before it
    seconds     wall time of the relaxations (the table's ``seconds`` and failed steps',
                those replayed from a journal included)
    cpu_seconds the same for the process (CPU) time, ``cpu_seconds`` (NaN when a replayed
                journal predates it)
    """

    table: pd.DataFrame
    critical: dict[int, CriticalStrain]
    histograms: dict[int, tuple[np.ndarray, np.ndarray]]
    seconds: float
    cpu_seconds: float = float("nan")


@dataclass(frozen=True)
class BendingRun:
    """Everything :func:`~lmpfiber.protocol.run_bending_sample` measured.

    table          one row per relaxed state of the bending engine (see :func:`~lmpfiber.protocol.run_bending_sample`)
    critical       the central-force :class:`CriticalStrain` of each direction (keyed +1, -1):
                   the gamma_c the sweeps are centred on
    kappa          bending rigidity (energy x length)
    l0             mean rest length (length)
    kappa_reduced  kappa~ = kappa / (mu l0^2)
    seconds        wall time of the relaxations: ``central`` (finding gamma_c), ``bending``
                   (the sweeps), ``total`` (those replayed from a journal included)
    cpu_seconds    the same for the process (CPU) time (NaN from journals that predate it)
    """

    table: pd.DataFrame
    critical: dict[int, CriticalStrain]
    kappa: float
    l0: float
    kappa_reduced: float
    seconds: dict[str, float]
    cpu_seconds: dict[str, float] = field(default_factory=dict)
