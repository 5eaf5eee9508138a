"""Slow physics validation against the paper (run with: pytest -m slow -o addopts="" -s).

10 triangular networks, z = 3.3, W = 50 (and W = 20), positive shear: mean gamma_c with its
standard error and mean K_c, next to the published gamma_c ~ 0.27 and K_c ~ 0.01 (the paper's
Fig. 7b gives K_c normalized by the length density rho = sum l0 / area, so both are shown).
K_c decreases slowly with W, so W = 20 may sit above the published large-W value. The seeds
run in parallel, one process per core.

Minimizer: FIRE to ftol = 1e-12 with the trust-region Newton polish (``polish="newton"``):
plain FIRE stalls near gamma_c (W = 20 seed 4, W = 50 seed 1: fnorm ~1e-11 .. 1e-10 after
3 x 1e6 iterations, refused with ConvergenceError), and a looser ftol (1e-10) does not
resolve sigma ~ 1e-8 at Dgamma = 1e-6, so K_c would be wrong. W = 50 uses the settled-rigidity
protocol (``Protocol(settle=0.25)``; converging every trial costs ~45 min CPU per sample
there). The largest |sigma| of the states classified floppy is printed (near the threshold:
states just above gamma_c).
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

SEEDS = range(1, 11)
SETTLE = {20: None, 50: 0.25}


def _critical(W: int, seed: int) -> tuple[float, float, float, str]:
    """(gamma_c, K_c, K_c / rho, report line) of one network, positive shear."""
    import time

    from lmpfiber.generators import triangular
    from lmpfiber.lammps import LammpsShear, Minimizer
    from lmpfiber.protocol import Protocol, critical_strain

    net = triangular(W=W, z=3.3, seed=seed)
    rho = net.length_density
    c0 = time.process_time()
    with LammpsShear(net, minimizer=Minimizer(polish="newton")) as sim:
        r = critical_strain(sim, Protocol(settle=SETTLE[W]))
    line = (f"seed {seed}: gamma_c = {r.gamma_c:.9f} (width {r.width:.1e}), K_c = {r.K_c:.5f}, "
            f"K_c/rho = {r.K_c / rho:.5f}, floppy |sigma| <= {r.floppy_sigma_max:.1e}, "
            f"{r.minimizations} minimizations, {r.iterations} iterations, "
            f"{time.process_time() - c0:.0f} s CPU")
    return r.gamma_c, r.K_c, r.K_c / rho, line


@pytest.mark.slow
@pytest.mark.parametrize("W", [20, 50])
def test_triangular_z33_gamma_c_and_K_c(W):
    with ProcessPoolExecutor(max_workers=os.cpu_count(),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(_critical, [W] * len(SEEDS), SEEDS))
    for *_, line in results:
        print(line, flush=True)
    gc, kc, kc_rho = (np.array([r[i] for r in results]) for i in range(3))
    sem = gc.std(ddof=1) / np.sqrt(len(gc))
    print(f"W = {W}: mean gamma_c = {gc.mean():.4f} +- {sem:.4f} (published ~0.27); mean K_c = "
          f"{kc.mean():.4f} +- {kc.std(ddof=1) / np.sqrt(len(kc)):.4f}, mean K_c/rho = "
          f"{kc_rho.mean():.4f} (published ~0.01)", flush=True)
    assert abs(gc.mean() - 0.27) < 3 * sem + 0.02
    assert 0.003 < kc_rho.mean() < 0.05
