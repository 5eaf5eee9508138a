"""Slow physics validation against the paper (run with: pytest -m slow -o addopts="" -s).

It runs ``benchmarks/validation.py``, the ensemble script whose table the README shows.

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

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

VALIDATION = Path(__file__).parents[2] / "benchmarks" / "validation.py"
SEEDS = range(1, 11)
SETTLE = {20: "off", 50: "0.25"}


@pytest.mark.slow
@pytest.mark.parametrize("W", [20, 50])
def test_triangular_z33_gamma_c_and_K_c(W, tmp_path):
    """Runs benchmarks/validation.py (the README's ensemble) into a fresh store."""
    run = subprocess.run([sys.executable, str(VALIDATION), "--W", str(W), "--seeds",
                          *map(str, SEEDS), "--workers", str(os.cpu_count()),
                          "--settle", SETTLE[W], "--store", str(tmp_path)],
                         capture_output=True, text=True)
    print(run.stdout, run.stderr[-2000:], flush=True)
    assert run.returncode == 0
    rows = [json.loads(p.read_text()) for p in tmp_path.glob(f"W{W}_seed*.json")]
    assert sorted(r["seed"] for r in rows) == list(SEEDS)
    gc = np.array([r["gamma_c"] for r in rows])
    kc_rho = np.array([r["K_c"] / r["rho"] for r in rows])
    sem = gc.std(ddof=1) / np.sqrt(len(gc))
    assert abs(gc.mean() - 0.27) < 3 * sem + 0.02
    assert 0.003 < kc_rho.mean() < 0.05
