"""Bending along fibers (paper Appendix): E_b = kappa/2 sum (theta - theta0)^2 / l_ijk,0.

Conventions: the sum runs over consecutive bonds i-j, j-k of one fiber (``Network.angles``);
l_ijk,0 = (l_ij,0 + l_jk,0) / 2; fibers are straight at rest (theta0 = pi), so the energy is
harmonic in the deflection phi = pi - theta (radians). kappa has units energy x length; the
dimensionless rigidity is kappa~ = kappa / (mu l0^2) (:func:`reduced_kappa`).

LAMMPS form. ``angle_style harmonic`` and every style written in theta clamp sin(theta) near
180 degrees, so their forces stop matching the energy for phi < 1e-3. Styles written in
c = cos(theta) have no such clamp. We therefore write phi^2 as a polynomial in
x = 1 + cos(theta) = 2 sin^2(phi/2),

    phi^2 ~= 2 x + b2 x^2 + ... + b6 x^6,

exact to leading order (the small-deflection limit) and fitted (minimax over relative energy
and force error) on 0 < phi <= FIT_RANGE. Re-expanded in cos(n theta) it becomes one
``angle_style fourier`` term (n <= 2) plus ``cosine/periodic`` terms for n = 3..6 on the same
triplet (``angle_style hybrid``). Relative error in energy and force: < 6e-7 for
phi <= 1.2 rad, 6e-4 at 1.5 rad (see tests); at phi < 1e-5 the energy (not the force) is
limited by the double-precision cancellation of the cosine terms, ~3e-16 kappa / l absolute.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import chebyshev, polynomial

from .conventions import MU
from ..errors import ParameterError
from .network import Network

#: Deflections (rad) on which the cosine series is fitted to the exact harmonic energy.
FIT_RANGE = 1.2
#: Highest harmonic cos(n theta) of the series (cosine/periodic allows n <= 6).
DEGREE = 6
#: Number of LAMMPS angle entries per bending triplet (fourier + cosine/periodic n = 3..6).
TERMS_PER_ANGLE = DEGREE - 1


def reduced_kappa(kappa: float, mu: float = MU, l0: float = 1.0) -> float:
    """kappa~ = kappa / (mu l0^2)."""
    return kappa / (mu * l0 * l0)


@functools.cache
def deflection_series() -> np.ndarray:
    """Coefficients (b1 .. b6) of phi^2 ~= sum_k b_k x^k, x = 1 + cos(theta), with b1 = 2."""
    phi = np.linspace(FIT_RANGE / 3000, FIT_RANGE, 3000)
    x = 2.0 * np.sin(phi / 2) ** 2
    k = np.arange(2, DEGREE + 1)
    # relative energy error and relative error of dE/dphi = P'(x) sin(phi) against 2 phi
    a = np.vstack([x[:, None] ** k / phi[:, None] ** 2,
                   k * x[:, None] ** (k - 1) * (np.sin(phi) / (2 * phi))[:, None]])
    r = np.r_[(phi ** 2 - 2 * x) / phi ** 2, (phi - np.sin(phi)) / phi]
    w = np.full(len(r), 1.0 / len(r))
    for _ in range(300):  # Lawson's iteration: weighted least squares -> minimax
        b = np.linalg.lstsq(a * np.sqrt(w)[:, None], r * np.sqrt(w), rcond=None)[0]
        w *= np.abs(a @ b - r) + 1e-300
        w /= w.sum()
    return np.r_[2.0, b]


def series_energy(theta: np.ndarray) -> np.ndarray:
    """The series approximation of phi^2 (dimensionless) at angles ``theta`` (rad)."""
    x = 1.0 + np.cos(theta)
    return polynomial.polyval(x, np.r_[0.0, deflection_series()])


def cosine_harmonics() -> np.ndarray:
    """d_0 .. d_6 with phi^2 ~= sum_n d_n cos(n theta)."""
    in_x = np.r_[0.0, deflection_series()]
    in_c = np.zeros(DEGREE + 1)
    for k, bk in enumerate(in_x):  # x = 1 + c
        in_c[: k + 1] += bk * polynomial.polypow([1.0, 1.0], k)
    return chebyshev.poly2cheb(in_c)


def lammps_angle_coeffs(k: float) -> list[str]:
    """``angle_coeff`` arguments (hybrid style name first) of the TERMS_PER_ANGLE terms that
    together give E = k/2 phi^2 for one triplet (k = kappa / l_ijk,0, energy units)."""
    d = 0.5 * k * cosine_harmonics()
    coeffs, offset = [], 0.0
    for n in range(3, DEGREE + 1):
        # cosine/periodic: E = (2/n^2) C [1 - B (-1)^n cos(n theta)], C >= 0, B = +-1
        c = float(0.5 * n * n * abs(d[n]))
        b = -int(np.sign(d[n]) or 1) * (-1) ** n
        offset += 2.0 * c / (n * n)
        coeffs.append(f"cosine/periodic {c!r} {b} {n}")
    # fourier: E = K [C0 + C1 cos(theta) + C2 cos(2 theta)]; C0 cancels the periodic offsets
    fourier = f"fourier 1.0 {float(d[0] - offset)!r} {float(d[1])!r} {float(d[2])!r}"
    return [fourier] + coeffs


def bending_triplets(network: Network) -> tuple[np.ndarray, np.ndarray]:
    """Triplets (i, j, k) of consecutive fiber bonds and their l_ijk,0 = (l_ij,0 + l_jk,0)/2.

    Raises :class:`ParameterError` (name ``kappa``) when the network has no fibers or a
    fiber is not straight at rest (the bending energy assumes theta0 = pi).
    """
    triplets, bond_pairs = network.angles(), network.angle_bonds()
    if not len(triplets):
        raise ParameterError("kappa", "bending needs fibers, and this network has none "
                                      "(Voronoi and packing networks have no fibers): use kappa = 0")
    pos = network.positions
    a = network.box.minimum_image(pos[triplets[:, 0]] - pos[triplets[:, 1]])
    b = network.box.minimum_image(pos[triplets[:, 2]] - pos[triplets[:, 1]])
    phi = np.pi - np.arctan2(np.abs(_cross(a, b)), np.einsum("ij,ij->i", a, b))
    if phi.max() > 1e-8:
        raise ParameterError("kappa", f"fibers must be straight at rest for bending; largest "
                                      f"rest deflection {phi.max():.3g} rad")
    return triplets, network.rest_lengths[bond_pairs].mean(axis=1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a x b| as a signed scalar in 2D, its norm in 3D."""
    if a.shape[1] == 2:
        return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return np.linalg.norm(np.cross(a, b), axis=1)
