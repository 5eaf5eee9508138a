"""The 3D relaxation (CHOLMOD in the Newton ladder) keeps gamma_c of the W = 10 3D packing
networks (tests/data, written once by ``lmpfiber generate packing --dim 3 --W 10 --z 3.3
--seed S`` at commit f04f65a) as qdldl gave it on that commit, and K_c within the relaxation
path's spread (``docs/notes/3d-relaxation-2026-12-21.md``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lmpfiber.io import read_data

DATA = Path(__file__).parents[1] / "data"
#: gamma_c(+) and K_c of ``lmpfiber critical`` (paper preset) with qdldl, commit f04f65a
QDLDL = {1: (0.6149367475509644, 0.00594390227668259),
         2: (0.6278402662277219, 0.01342949539081559),
         3: (0.6592969465255737, 0.015895426913880652)}
#: K_c comes from the first two sweep states (gamma_c + 1e-6, + 1.33e-6), and those relax to
#: other points of the near-critical valley when the round-off of the factorization changes
#: (seed 3 with CHOLMOD: sigma 1.68686e-8 / 2.21908e-8 against qdldl's 1.68838e-8 /
#: 2.21852e-8, both converged to ftol: K_c 3.9e-3 apart), or start 4e-8 higher when a late
#: bisection trial is classified the other way (seed 1: K_c 1.7e-2 apart); the 2D notes
#: measure 1e-4 .. 4e-2 between relaxation strategies. gamma_c moves by <= 4 brackets.
K_C_RTOL = 5e-2


def data_file(seed: int) -> Path:
    return DATA / f"packing3d_W10_z3.3_seed{seed}.data"


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_w10_networks_are_diluted_3d_packings(seed):
    """The kept networks: 3D, ~780 nodes of the 1000 particles, z = 2 Nb / N = 3.3."""
    net = read_data(data_file(seed), dim=3)
    assert net.dim == 3 and 700 < net.n_nodes <= 1000
    assert 2 * net.n_bonds / net.n_nodes == pytest.approx(3.3, abs=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_w10_gamma_c_and_K_c_as_with_qdldl(seed):
    """critical_strain(+) with the paper preset: gamma_c within 1e-6 of qdldl's, K_c within
    :data:`K_C_RTOL` (relative)."""
    from lmpfiber.engines.lammps import LammpsShear
    from lmpfiber.protocol import critical_strain, preset
    gamma_c, K_c = QDLDL[seed]
    chosen = preset("paper")
    with LammpsShear(read_data(data_file(seed), dim=3), minimizer=chosen.minimizer) as sim:
        found = critical_strain(sim, chosen.protocol, direction=1)
    assert abs(found.gamma_c - gamma_c) <= 1e-6
    assert np.isfinite(found.K_c) and abs(found.K_c - K_c) <= K_C_RTOL * K_c
