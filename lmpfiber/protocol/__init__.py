"""The paper's per-sample protocol: critical strain by bisection, then a sweep from it.

:mod:`.config` (settings), :mod:`.presets`, :mod:`.search` (bracketing, bisection, interpolated
trials), :mod:`.excess_sweep` (the sweep from gamma_c, K and K_c), :mod:`.runner` (relax, retry,
classify, observe, journal), :mod:`.sample` (the protocol on one network),
:mod:`.quasistatic` (a plain sweep on a strain grid).
"""

from .config import PHASES, SEARCHES, Protocol
from .presets import PRESETS, Preset, preset
from .quasistatic import strain_grid, sweep
from .results import BendingRun, CriticalStrain, SampleRun
from .sample import critical_strain, run_bending_sample, run_sample
from .search import interpolated_trial
from .excess_sweep import critical_modulus

__all__ = ["PHASES", "SEARCHES", "Protocol", "PRESETS", "Preset", "preset", "CriticalStrain",
           "SampleRun", "BendingRun", "critical_strain", "run_sample", "run_bending_sample",
           "critical_modulus", "interpolated_trial", "sweep", "strain_grid"]
