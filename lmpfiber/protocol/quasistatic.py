"""Plain quasi-static simple shear: relax at each strain of a grid, one table row per step."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np
import pandas as pd

from ..engines.base import ShearEngine, StepResult
from ..errors import ParameterError, check_range
from ..physics.conventions import shear_component
from ..physics.shear import differential_modulus


def sweep(engine: ShearEngine, gammas: Iterable[float], *, relax_first: bool = True,
          progress: Any = None) -> pd.DataFrame:
    """Quasi-static shear through ``gammas`` (in the order given); one table row per step.

    Columns: gamma, energy, sigma_xx ... sigma_yz, K (shear component of the engine's
    dimension, see :func:`differential_modulus`), iterations, evaluations, fnorm, fmax, stop,
    converged. When ``relax_first`` the starting strain is relaxed and recorded first.
    ``progress(row)`` is called with every row as it is recorded (the engine then holds its
    state).
    """
    rows = []

    def record(step: StepResult) -> None:
        rows.append(step.as_row())
        if progress is not None:
            progress(rows[-1])

    if relax_first:
        record(engine.relax())
    for g in gammas:
        record(engine.step_to(float(g)))
    table = pd.DataFrame(rows)
    comp = shear_component(engine.network.dim)
    table.insert(table.columns.get_loc("iterations"), "K",
                 differential_modulus(table["gamma"].to_numpy(), table[f"sigma_{comp}"].to_numpy()))
    return table


def strain_grid(gamma_max: float, dgamma: float) -> np.ndarray:
    """Strain steps dgamma, 2 dgamma, ... up to gamma_max (its sign is the direction), ending
    at gamma_max: when |gamma_max| is not a whole number of steps, the last step is shorter.

    ``dgamma`` must be in (0, |gamma_max|] and gamma_max finite and non-zero
    (:class:`~lmpfiber.errors.ParameterError`)."""
    check_range("gamma_max", gamma_max)
    if gamma_max == 0:
        raise ParameterError("gamma_max", "must be non-zero (its sign is the direction), got 0",
                             value=gamma_max)
    check_range("dgamma", dgamma, 0.0, abs(gamma_max), lo_open=True)
    n = int(np.floor(abs(gamma_max) / dgamma + 1e-9))
    grid = dgamma * np.arange(1, n + 1)
    if abs(gamma_max) - n * dgamma > 1e-9 * dgamma:
        grid = np.append(grid, abs(gamma_max))
    return np.sign(gamma_max) * grid
