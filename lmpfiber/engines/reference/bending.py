"""Exact bending energy, gradient, Hessian and stress along fibers (paper Appendix).

E_b = sum_t k_t / 2 * phi_t^2 with k_t = kappa / l_ijk,0 (energy units) and phi_t the
deflection of triplet t = (i, j, k): the angle between u = r_j - r_i and v = r_k - r_j
(minimum-image vectors), computed with atan2 so it is exact at phi -> 0 (straight fibers):
phi = atan2(u x v, u . v), signed in 2D, atan2(|u x v|, u . v) >= 0 in 3D.
Independent of the LAMMPS cosine series of :mod:`lmpfiber.physics.bending`, which it checks.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ...physics.network import Box


def _vectors(positions: np.ndarray, box: Box, triplets: np.ndarray):
    pos = np.asarray(positions, dtype=float)
    u = box.minimum_image(pos[triplets[:, 1]] - pos[triplets[:, 0]])
    v = box.minimum_image(pos[triplets[:, 2]] - pos[triplets[:, 1]])
    return u, v


def _phi_and_derivatives(u: np.ndarray, v: np.ndarray):
    """phi, and d(phi^2/2)/du, d(phi^2/2)/dv, each (Nt, dim)."""
    d = np.einsum("ij,ij->i", u, v)
    if u.shape[1] == 2:
        c = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        phi = np.arctan2(c, d)
        dc_du = np.stack([v[:, 1], -v[:, 0]], 1)
        dc_dv = np.stack([-u[:, 1], u[:, 0]], 1)
        q = c * c + d * d
        # d phi = (d dc - c dd) / q, with dd/du = v, dd/dv = u
        dphi_du = (d[:, None] * dc_du - c[:, None] * v) / q[:, None]
        dphi_dv = (d[:, None] * dc_dv - c[:, None] * u) / q[:, None]
        return phi, phi[:, None] * dphi_du, phi[:, None] * dphi_dv
    w = np.cross(u, v)
    s = np.linalg.norm(w, axis=1)
    phi = np.arctan2(s, d)
    q = s * s + d * d
    # ds/du = (v x w)/s, ds/dv = (w x u)/s, so phi dphi/du = (phi/s) d (v x w)/q - phi s v/q;
    # phi/s -> 1/d as s -> 0
    ratio = np.divide(phi, s, out=1.0 / d, where=s > 0)
    g_u = ((ratio * d)[:, None] * np.cross(v, w) - (phi * s)[:, None] * v) / q[:, None]
    g_v = ((ratio * d)[:, None] * np.cross(w, u) - (phi * s)[:, None] * u) / q[:, None]
    return phi, g_u, g_v


def deflections(positions: np.ndarray, box: Box, triplets: np.ndarray) -> np.ndarray:
    """Deflection phi (rad) of every triplet (signed in 2D)."""
    return _phi_and_derivatives(*_vectors(positions, box, triplets))[0]


def bending_energy(positions: np.ndarray, box: Box, triplets: np.ndarray, k: np.ndarray) -> float:
    """E_b = sum k/2 phi^2 (energy units)."""
    phi = deflections(positions, box, triplets)
    return float(0.5 * np.sum(k * phi * phi))


def _node_gradients(u, v, k):
    """dE_b/dr for the three nodes of each triplet, (Nt, 3, dim)."""
    _, g_u, g_v = _phi_and_derivatives(u, v)
    g_u, g_v = k[:, None] * g_u, k[:, None] * g_v
    # u = r_j - r_i, v = r_k - r_j
    return np.stack([-g_u, g_u - g_v, g_v], axis=1)


def bending_gradient(positions: np.ndarray, box: Box, triplets: np.ndarray,
                     k: np.ndarray) -> np.ndarray:
    """dE_b/dx, shape (N, dim)."""
    pos = np.asarray(positions, dtype=float)
    g = _node_gradients(*_vectors(pos, box, triplets), k)
    out = np.zeros_like(pos)
    for m in range(3):
        np.add.at(out, triplets[:, m], g[:, m])
    return out


def bending_hessian(positions: np.ndarray, box: Box, triplets: np.ndarray, k: np.ndarray,
                    h: float = 1e-6) -> sp.csr_matrix:
    """Hessian of E_b, sparse (N*dim, N*dim): central differences (step h, length units) of
    the exact per-triplet gradient, symmetrized; relative error ~ h^2."""
    pos = np.asarray(positions, dtype=float)
    n, dim = pos.shape
    u0, v0 = _vectors(pos, box, triplets)
    nt = len(triplets)
    block = np.zeros((nt, 3 * dim, 3 * dim))
    for m in range(3):
        for a in range(dim):
            e = np.zeros(dim)
            e[a] = h
            # node m moved by e: u = r_j - r_i, v = r_k - r_j
            du = {0: -e, 1: e, 2: 0 * e}[m]
            dv = {0: 0 * e, 1: -e, 2: e}[m]
            gp = _node_gradients(u0 + du, v0 + dv, k).reshape(nt, -1)
            gm = _node_gradients(u0 - du, v0 - dv, k).reshape(nt, -1)
            block[:, :, m * dim + a] = (gp - gm) / (2 * h)
    block = 0.5 * (block + block.transpose(0, 2, 1))
    dof = (triplets[:, :, None] * dim + np.arange(dim)).reshape(nt, -1)
    rows = np.broadcast_to(dof[:, :, None], block.shape).ravel()
    cols = np.broadcast_to(dof[:, None, :], block.shape).ravel()
    return sp.coo_matrix((block.ravel(), (rows, cols)), shape=(n * dim, n * dim)).tocsr()


def bending_stress(positions: np.ndarray, box: Box, triplets: np.ndarray,
                   k: np.ndarray) -> np.ndarray:
    """Bending part of sigma_ab = (1/V) sum (dE/du_a u_b + dE/dv_a v_b), Voigt order (6,)."""
    u, v = _vectors(positions, box, triplets)
    _, g_u, g_v = _phi_and_derivatives(u, v)
    s = (np.einsum("t,ta,tb->ab", k, g_u, u) + np.einsum("t,ta,tb->ab", k, g_v, v)) / box.volume
    dim = u.shape[1]
    full = np.zeros((3, 3))
    full[:dim, :dim] = s
    return np.array([full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]])
