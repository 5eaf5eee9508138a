"""The toy model of docs/howto-add-model.md, added as the page says, works everywhere."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.cli import main
from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.errors import ParameterError
from lmpfiber.io import read_data
from lmpfiber.models import MODELS, generate, register, unregister
from lmpfiber.protocol import critical_strain, preset

from pages import run_block


@pytest.fixture
def square():
    yield run_block("docs/howto-add-model.md")["square"]
    unregister("square")


def test_the_toy_model_is_a_model(square, tmp_path):
    assert MODELS["square"].generator is square
    full = generate("square", W=6, seed=0, diagonals=True)
    assert full.z == pytest.approx(8.0) and full.n_bonds == 4 * 36
    net = generate("square", W=8, z=3.3, seed=1, diagonals=True)
    assert abs(net.z - 3.3) <= 2 / net.n_nodes
    assert net == generate("square", W=8, z=3.3, seed=1, diagonals=True)
    data = tmp_path / "square.data"
    assert main(["generate", "square", "--W", "8", "--z", "3.3", "--seed", "1", "--diagonals",
                 "-o", str(data)]) == 0
    np.testing.assert_allclose(read_data(data).positions, net.positions, atol=1e-12)
    assert main(["generate", "triangular", "--W", "8", "--seed", "1", "--diagonals",
                 "-o", str(data)]) == 2  # an option of another model
    with pytest.raises(ParameterError, match="^name:"):  # one model per name
        register("square")(square)


def test_the_toy_model_has_a_critical_strain(square):
    net = generate("square", W=8, z=3.3, seed=1, diagonals=True)
    fast = preset("fast")
    with LammpsShear(net, minimizer=fast.minimizer) as sim:
        result = critical_strain(sim, fast.protocol)
    assert 0.1 < result.gamma_c < 1.0 and result.K_c > 0
