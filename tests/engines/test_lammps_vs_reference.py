"""LAMMPS against the independent scipy reference on the same strain path."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.protocol.quasistatic import strain_grid, sweep

GRID = strain_grid(0.5, 0.05)


@pytest.fixture(scope="module")
def reference(diluted12):
    return sweep(ReferenceShear(diluted12), GRID)


@pytest.mark.parametrize("style", ["fire", "cg"])
def test_sigma_matches_reference(diluted12, reference, style):
    with LammpsShear(diluted12, minimizer=Minimizer(style=style)) as sim:
        lmp = sweep(sim, GRID)
    assert lmp["converged"].all() and reference["converged"].all()
    rigid = reference["sigma_xy"].to_numpy() > 1e-8
    assert rigid.sum() >= 5 and (~rigid).sum() >= 3
    for col in ("sigma_xy", "sigma_xx", "sigma_yy", "energy"):
        np.testing.assert_allclose(lmp[col][rigid], reference[col][rigid], rtol=1e-6)
    np.testing.assert_allclose(lmp["sigma_xy"][~rigid], 0.0, atol=1e-11)
    np.testing.assert_allclose(lmp["K"][rigid][1:], reference["K"][rigid][1:], rtol=1e-5)
