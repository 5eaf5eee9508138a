"""The paper's per-sample protocol: critical strain by bisection, then a sweep from it."""

from .quasistatic import strain_grid, sweep
from .runner import (PHASES, SEARCHES, BendingRun, CriticalStrain, Protocol, SampleRun,
                     critical_modulus, critical_strain, interpolated_trial, run_bending_sample,
                     run_sample)

__all__ = ["PHASES", "SEARCHES", "Protocol", "CriticalStrain", "SampleRun", "BendingRun",
           "critical_strain", "run_sample", "run_bending_sample", "critical_modulus",
           "interpolated_trial", "sweep", "strain_grid"]
