"""Differential nonaffinity of a strain step (paper Eq. 7).

dGamma = <|du_NA|^2> / (l^2 dgamma^2), with l the mean rest length and du_NA the nonaffine
displacement of every node over one strain step (:func:`nonaffine_displacements`,
:func:`differential_nonaffinity`). Dimensionless.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, check_range
from ..physics.conventions import SHEAR_TILT
from ..physics.network import Box
from .registry import RelaxedState, register


def nonaffine_displacements(start: np.ndarray, end: np.ndarray, box_end: Box,
                            dgamma: float) -> np.ndarray:
    """Nonaffine displacement du_NA of every node over one strain step, shape (N, dim).

    ``start``/``end`` are node positions before and after the step (either may be wrapped into
    the box or not), ``box_end`` the box after it, ``dgamma`` the strain increment. The affine
    part of simple shear is x += dgamma y (2D) or x += dgamma z (3D); the remainder is taken as
    the minimum image in ``box_end`` (valid while |du_NA| is below half a box width) and its
    mean, a rigid translation (zero mode), is removed.
    """
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    if start.shape != end.shape or start.ndim != 2 or start.shape[1] != box_end.dim:
        raise ParameterError("end", f"positions must both have shape (N, {box_end.dim}), got "
                                    f"{start.shape} and {end.shape}")
    _, moved, grad_axis = SHEAR_TILT[box_end.dim]
    affine = start.copy()
    affine[:, moved] += float(dgamma) * start[:, grad_axis]
    u = box_end.minimum_image(end - affine)
    return u - u.mean(axis=0)


def differential_nonaffinity(displacements: np.ndarray, dgamma: float,
                             length: float) -> float:
    """dGamma = <|du_NA|^2> / (length^2 dgamma^2) (paper Eq. 7), dimensionless; ``length`` is
    the typical bond length (lmpfiber uses the mean rest length)."""
    check_range("length", float(length), 0.0, lo_open=True)
    if dgamma == 0 or not np.isfinite(dgamma):
        raise ParameterError("dgamma", f"must be finite and nonzero, got {dgamma!r}")
    u = np.asarray(displacements, dtype=float)
    return float(np.mean(np.sum(u * u, axis=1)) / (length * dgamma) ** 2)


@register("nonaffinity")
def _nonaffinity(state: RelaxedState) -> dict[str, float]:
    """step_dgamma, the strain of the step that made the state, and its dGamma (NaN for a
    state relaxed in place)."""
    dGamma = float("nan")
    if state.dgamma != 0:
        u = nonaffine_displacements(state.start, state.positions, state.box, state.dgamma)
        dGamma = differential_nonaffinity(u, state.dgamma, state.length)
    return {"step_dgamma": state.dgamma, "dGamma": dGamma}
