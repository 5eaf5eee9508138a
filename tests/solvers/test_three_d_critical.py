"""The 3D relaxation (CHOLMOD in the Newton ladder) keeps gamma_c and K_c of the W = 10 3D
packing networks (tests/data, written once by ``lmpfiber generate packing --dim 3 --W 10
--z 3.3 --seed S`` at commit f04f65a) as qdldl gave them on that commit
(``docs/notes/3d-relaxation-2026-12-21.md``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lmpfiber.io import read_data

DATA = Path(__file__).parents[1] / "data"
#: gamma_c(+) and K_c of ``lmpfiber critical`` (paper preset) with qdldl, commit f04f65a
QDLDL = {1: (0.6149367475509644, 0.00594390227668259), 2: (None, None),
         3: (0.6592969465255737, 0.015895426913880652)}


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
    """critical_strain(+) with the paper preset: gamma_c and K_c within 1e-6 of qdldl's."""
    from lmpfiber.engines.lammps import LammpsShear
    from lmpfiber.protocol import critical_strain, preset
    gamma_c, K_c = QDLDL[seed]
    if gamma_c is None:
        pytest.skip("no qdldl reference recorded for this seed")
    chosen = preset("paper")
    with LammpsShear(read_data(data_file(seed), dim=3), minimizer=chosen.minimizer) as sim:
        found = critical_strain(sim, chosen.protocol, direction=1)
    assert abs(found.gamma_c - gamma_c) <= 1e-6
    if K_c is not None:
        assert abs(found.K_c - K_c) <= 1e-6 and np.isfinite(found.K_c)
