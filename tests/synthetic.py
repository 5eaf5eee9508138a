"""Synthetic ensembles with known exponents, in the tidy-table layout of lmpfiber.analysis.

Central-force sweeps follow the finite-size scaling forms of the paper (Sec. III) with
x = Dgamma W^(1/nu):

    K - K_c0 = A W^(-f/nu) F(x),   F(x) = x (1 + x^20)^((f - 1)/20)   (x for x < 1, x^f above)
    dGamma   = B W^(lambda/nu) H(x), H(x) = (1 + x^4)^(-lambda/4)     (constant, then x^-lambda)
    M_k      = c_k Dgamma^(q_k)

with a lognormal amplitude per curve (sample-to-sample spread) and lognormal noise per point.
K_c is the K of the first sweep point, as in a real record. Bend-stabilized samples follow the
Widom form K = |Dgamma|^f G(kappa / |Dgamma|^phi) (paper Eq. 7).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: The protocol's sweep grid: 1e-6 .. 1, 8 points per decade.
GRID = 10.0 ** (np.arange(-48, 1) / 8)
#: Sharpness of the crossover of F (the paper: it changes form at x = 1; a sharp one keeps the
#: window fit from the crossover) and of H (smooth: the paper coarse-grains dGamma by pairs).
M, M_H = 20, 4


def _state_rows(W, seed, d, gamma_c, extra, excess, columns):
    n = len(excess)
    return pd.DataFrame({"model": "triangular", "W": W, "seed": seed, "direction": d,
                         "gamma_c": d * gamma_c, "excess": excess,
                         "gamma": d * gamma_c + d * excess, "dim": 2, "mu": 1.0,
                         "n_nodes": W * W, "n_bonds": int(1.65 * W * W), "converged": True,
                         **extra, **{k: np.broadcast_to(v, n) for k, v in columns.items()}})


def central_ensemble(Ws=(16, 32, 64), n_seeds=10, *, f=0.8, nu=1.4, lam=1.8,
                     q=(1.3, 2.5, 3.7), spread=0.15, noise=0.03, seed=0,
                     Kc_inf=0.01, rho=1.7, z=3.3) -> pd.DataFrame:
    """Sweeps of ``n_seeds`` networks per size, both directions, plus one floppy bisection
    state per curve. V(gamma_c) = 0.25 W^-2; <K_c / rho> = Kc_inf + 0.2 / W; psi_c ~ 0.5."""
    rng = np.random.default_rng(seed)
    frames = []
    for W in Ws:
        x = GRID * W ** (1 / nu)
        for s in range(n_seeds):
            gamma_c = 0.3 + 0.5 / W * rng.standard_normal()
            Kc0 = rho * (Kc_inf + 0.2 / W) * (1 + 0.2 * rng.standard_normal())
            psi_c = float(np.clip(0.5 + 0.05 * rng.standard_normal(), 0.05, 0.95))
            for d in (1, -1):
                def noisy():
                    return np.exp(noise * rng.standard_normal(GRID.size))
                amp = np.exp(spread * rng.standard_normal(2))
                K = Kc0 + amp[0] * W ** (-f / nu) * x * (1 + x ** M) ** ((f - 1) / M) * noisy()
                cols = {"phase": "sweep", "K": K, "K_c": K[0], "sigma": d * Kc0 * GRID * noisy(),
                        "energy": 0.5 * Kc0 * GRID ** 2 * noisy(),
                        "psi": psi_c + (1 - psi_c) * GRID,
                        "dGamma": amp[1] * W ** (lam / nu) * (1 + x ** M_H) ** (-lam / M_H)
                        * noisy(),
                        "rigid": True}
                for k, qk in enumerate(q, start=1):
                    cols[f"M{k}"] = 0.1 ** k * GRID ** qk * noisy()
                extra = {"z": z, "z_network": z, "kappa": 0.0, "rho": rho}
                frames.append(_state_rows(W, s, d, gamma_c, extra, GRID, cols))
                floppy = {"phase": "bisection", "K": np.nan, "K_c": K[0], "sigma": 0.0,
                          "energy": 0.0, "psi": 0.0, "dGamma": np.nan, "rigid": False,
                          "M1": 0.0, "M2": 0.0, "M3": 0.0}
                frames.append(_state_rows(W, s, d, gamma_c, extra, np.array([-1e-3]), floppy))
    return pd.concat(frames, ignore_index=True)


def bending_ensemble(W=64, n_seeds=8, kappas=(1e-5, 1e-4), *, f=0.8, phi=2.6, spread=0.1,
                     noise=0.02, seed=1, m=3) -> pd.DataFrame:
    """Bend-stabilized sweeps on both sides of gamma_c, K = |Dgamma|^f G(kappa/|Dgamma|^phi)
    with G_-(y) = y (1 + y^m)^((f/phi - 1)/m) below and G_+(y) = (1 + y^m)^(f/(m phi)) above."""
    rng = np.random.default_rng(seed)
    side = 10.0 ** (np.arange(-24, 1) / 8)
    excess = np.r_[-side[::-1], side]
    frames = []
    for s in range(n_seeds):
        gamma_c = 0.3 + 0.5 / W * rng.standard_normal()
        for d in (1, -1):
            amp = np.exp(spread * rng.standard_normal())
            for kappa in kappas:
                y = kappa / np.abs(excess) ** phi
                G = np.where(excess < 0, y * (1 + y ** m) ** ((f / phi - 1) / m),
                             (1 + y ** m) ** (f / (m * phi)))
                K = amp * np.abs(excess) ** f * G * np.exp(noise * rng.standard_normal(excess.size))
                cols = {"phase": np.where(excess < 0, "below", "above"), "K": K, "rigid": True}
                extra = {"z": 3.3, "z_network": 3.3, "kappa": kappa, "rho": 1.7, "K_c": np.nan}
                frames.append(_state_rows(W, s, d, gamma_c, extra, excess, cols))
    return pd.concat(frames, ignore_index=True)
