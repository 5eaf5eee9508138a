"""The independent scipy reference engine: analytic lattice modulus, relaxation, state."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber import ParameterError
from lmpfiber.engines.reference import ReferenceShear, objective
from lmpfiber.physics.energy import (
    energy,
    stress,
)
from lmpfiber.protocol.quasistatic import sweep

SQRT3 = np.sqrt(3.0)
VOIGT_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (0, 2): 4, (1, 2): 5}
from networks import args_of, diluted_lattice, random_network, triangular_lattice


# -- engine -------------------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [1.0, 2.0])
def test_triangular_lattice_shear_modulus(mu):
    """Full triangular lattice: G = sqrt(3)/4 mu/l0, from sigma/gamma and from the slope."""
    expected = SQRT3 / 4.0 * mu
    engine = ReferenceShear(triangular_lattice(8), mu=mu)
    table = sweep(engine, [1e-6, 2e-6])
    assert table["converged"].all()
    assert table["energy"].iloc[0] == pytest.approx(0.0, abs=1e-28)
    sigma = table["sigma_xy"].to_numpy()
    assert sigma[1] / 1e-6 == pytest.approx(expected, rel=1e-6)
    assert (sigma[2] - sigma[1]) / 1e-6 == pytest.approx(expected, rel=1e-6)
    assert table["K"].iloc[1] == pytest.approx(expected, rel=1e-6)


def test_affine_step_of_full_lattice():
    net = triangular_lattice(6)
    engine = ReferenceShear(net)
    result = engine.step_to(0.01)
    affine = net.positions.copy()
    affine[:, 0] += 0.01 * net.positions[:, 1]
    np.testing.assert_allclose(engine.positions(), affine, rtol=0, atol=1e-9)
    assert result.converged and result.fmax < 1e-12
    assert result.fnorm >= result.fmax


def test_strain_is_unwrapped_and_tilt_wrapped():
    net = triangular_lattice(6)
    lx, ly = net.box.lengths
    engine = ReferenceShear(net)
    result = engine.step_to(0.7)  # tilt 0.7 Ly > Lx/2: one box period is subtracted
    assert engine.gamma == 0.7
    assert engine.box.shear_tilt == pytest.approx(0.7 * ly - lx, rel=1e-14)
    unwrapped = net.box.with_shear_tilt(0.7 * ly)
    assert result.energy == pytest.approx(
        energy(engine.positions(), unwrapped, net.bonds, net.rest_lengths), rel=1e-12)
    assert result.energy > 0.1 and result.converged


@pytest.mark.parametrize("dim", [2, 3])
def test_relax_prestressed_network(dim):
    net = random_network(dim)
    engine = ReferenceShear(net, mu=1.7)
    e0 = energy(net.positions, *args_of(net), 1.7)
    result = engine.step_to(0.03)
    assert result.converged and result.fmax < 1e-12 and result.stop == "max force < gtol"
    assert 0.0 < result.energy < e0
    assert engine.box.shear_tilt == pytest.approx(net.box.shear_tilt
                                                  + 0.03 * net.box.gradient_length, rel=1e-14)
    assert result.stress == stress(engine.positions(), engine.box, net.bonds, net.rest_lengths,
                                   1.7)
    assert result.iterations > 0 and result.evaluations >= result.iterations


@pytest.mark.parametrize("dim", [2, 3])
def test_loosened_relaxation_stops_at_the_loosened_tolerance(dim):
    engine = ReferenceShear(random_network(dim), mu=1.7)
    loose = engine.step_to(0.03, loosen=1e6)
    assert loose.converged and 1e-12 <= loose.fmax < 1e-6
    tight = engine.relax()  # the engine's own tolerance again
    assert tight.converged and tight.fmax < 1e-12
    for bad in (0.5, float("inf")):
        with pytest.raises(ParameterError, match="^loosen:"):
            engine.relax(bad)


def test_floppy_network_relaxes_to_zero_energy():
    net = diluted_lattice(8, 0.5, seed=3)
    assert net.z < 3.5
    result = ReferenceShear(net).step_to(0.05)
    assert result.converged
    assert result.energy < 1e-20
    assert np.abs(result.stress).max() < 1e-12


def test_save_restore_round_trip():
    net = random_network(2, seed=1)
    engine = ReferenceShear(net)
    first = engine.step_to(0.02)
    state = engine.save_state()
    engine.step_to(0.05)
    engine.restore_state(state)
    assert engine.gamma == 0.02
    np.testing.assert_array_equal(engine.positions(), state.positions)
    again = engine.relax()
    assert again.energy == pytest.approx(first.energy, rel=1e-12)
    np.testing.assert_allclose(again.stress, first.stress, rtol=0, atol=1e-13)
    assert engine.step_to(0.05).converged


@pytest.mark.parametrize("kwargs", [{"gtol": 0.0}, {"mu": -1.0}, {"maxiter": 0},
                                    {"newton_maxiter": 1.5}])
def test_invalid_parameters(kwargs):
    with pytest.raises(ParameterError):
        ReferenceShear(triangular_lattice(4), **kwargs)


def test_objective_change_with_bending_matches_the_difference_of_totals():
    """``objective(...)``'s change on a network with bending terms: the bond part exact, the
    bending part a difference, both within the returned round-off of fun(x + p) - fun(x)."""
    rng = np.random.default_rng(5)
    net = random_network(2, seed=5)
    triplets = np.array([[i, j, k] for i, j, k in rng.integers(0, net.n_nodes, (20, 3))
                         if len({i, j, k}) == 3])
    k = rng.uniform(0.5, 2.0, len(triplets))
    fun, _, change = objective(net, net.box, 1.3, (net.box, triplets, k))
    x = net.positions.ravel()
    step = 1e-3 * rng.standard_normal(x.shape)
    de, tol = change(x, step)
    exact = fun(x + step)[0] - fun(x)[0]
    assert abs(de - exact) <= tol < 1e-6 * abs(exact)
    bonds_only = objective(net, net.box, 1.3)[2](x, step)[0]
    assert abs(de - bonds_only) > 1e-6 * abs(de)  # the bending part is in
