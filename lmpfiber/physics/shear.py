"""Simple shear kinematics and the differential shear modulus (paper Eq. 2 and Fig. 2).

* The box at strain gamma: shear tilt tilt0 + gamma L (:func:`strained_box`).
* K = d sigma / d gamma on a sweep (:func:`differential_modulus`).
"""

from __future__ import annotations

import numpy as np

from .conventions import tilt_from_strain
from .network import Box


def strained_box(box0: Box, gamma: float) -> Box:
    """Box of a network whose undeformed box is ``box0``, at simple-shear strain ``gamma``.

    Shear tilt tilt0 + gamma L (L = Ly in 2D, Lz in 3D), wrapped into [-Lx/2, Lx/2] by whole
    box periods (the same periodic lattice, and the reduced cell the minimum image needs).
    """
    tilt = tilt_from_strain(float(gamma), box0.shear_tilt, box0.gradient_length)
    lx = box0.lengths[0]
    return box0.with_shear_tilt(tilt - lx * np.round(tilt / lx))


def differential_modulus(gamma: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """K = d sigma / d gamma at every strain of a sweep.

    Scheme: second-order central differences on the (possibly non-uniform) strain grid
    (``numpy.gradient``), one-sided first-order differences at the two ends. NaN for fewer
    than two points.
    """
    gamma = np.asarray(gamma, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    if len(gamma) < 2:
        return np.full(len(gamma), np.nan)
    return np.gradient(sigma, gamma, edge_order=1)
