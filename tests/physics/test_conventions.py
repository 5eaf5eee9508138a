"""The conventions, each by a hand-computed value: K = mu/(2 l0), tension, gamma = tilt/L,
sigma = -p, z = 2 Nb/N, the force round-off floor and the default ftol."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.physics import conventions as c

EPS = float(np.finfo(float).eps)


def test_constants():
    assert c.MU == 1.0 and c.FTOL == 1e-12
    assert c.FTOL_FLOOR_MARGIN == 4.0 and c.FORCE_FLOOR_FACTOR == 0.3
    assert c.SHEAR_TILT == {2: ("xy", 0, 1), 3: ("xz", 0, 2)}
    assert c.VOIGT == ("xx", "yy", "zz", "xy", "xz", "yz")


def test_harmonic_k_is_paper_eq1():
    """K (r - r0)^2 = mu/2 (l - l0)^2 / l0 for K = mu / (2 l0)."""
    assert c.harmonic_k(2.0, mu=3.0) == 0.75
    assert c.harmonic_k(0.5) == 1.0  # default mu = 1
    np.testing.assert_array_equal(c.harmonic_k([1, 4], mu=2.0), [1.0, 0.25])
    l0, length, mu = 0.7, 0.9, 1.3
    assert c.harmonic_k(l0, mu) * (length - l0) ** 2 == pytest.approx(
        0.5 * mu * (length - l0) ** 2 / l0, rel=1e-15)


def test_bond_tension_sign_and_scale():
    assert c.bond_tension(1.5, 1.0, mu=2.0) == 1.0     # stretched: tension > 0
    assert c.bond_tension(0.5, 2.0) == -0.75           # compressed: < 0
    np.testing.assert_array_equal(c.bond_tension([1.0, 3.0], np.array([2.0, 2.0]), 4.0),
                                  [-2.0, 2.0])


def test_shear_strain_and_tilt():
    assert c.shear_component(2) == "xy" and c.shear_component(3) == "xz"
    assert c.strain_from_tilt(3.0, 1.0, 4.0) == 0.5
    assert c.strain_from_tilt(-1.0, 1.0, 4.0) == -0.5
    assert c.tilt_from_strain(0.5, 1.0, 4.0) == 3.0
    assert c.tilt_from_strain(-0.25, 2.0, 8.0) == 0.0
    for gamma in (-0.3, 0.0, 0.7, 2.5):  # the two are inverses, unwrapped
        assert c.strain_from_tilt(c.tilt_from_strain(gamma, 0.4, 3.0), 0.4, 3.0) == \
            pytest.approx(gamma, abs=1e-15)


def test_stress_is_minus_pressure():
    p = [1.0, -2.0, 0.0, 0.5, -0.25, 3]
    np.testing.assert_array_equal(c.stress_from_pressure(p), [-1.0, 2.0, 0.0, -0.5, 0.25, -3.0])
    assert c.stress_from_pressure(p).dtype == float
    assert c.stress_from_pressure([1, 2, 3, 4, 5, 6]).dtype == float  # integers too


def test_connectivity():
    assert c.connectivity(3, 2) == 3.0
    assert c.connectivity(7, 4) == 3.5
    assert c.connectivity(5, 0) == 0.0 and c.connectivity(0, 0) == 0.0
    # 10 bonds on 8 nodes, 2 of them of degree 2: 2 (10 - 2) / (8 - 2)
    assert c.crosslink_connectivity(10, 8, 2) == pytest.approx(16 / 6, rel=1e-15)
    assert c.crosslink_connectivity(10, 8, 0) == 2.5
    assert c.crosslink_connectivity(2, 2, 2) == 0.0  # nothing left but degree-2 nodes


def two_bond_network(box_length: float, l0: tuple[float, float]) -> Network:
    pos = [[0.0, 0.0], [l0[0], 0.0], [l0[0], l0[1]]]
    return Network(pos, Box((box_length, box_length / 2)), [[0, 1], [1, 2]], list(l0))


def test_force_floor():
    """0.3 eps L sqrt(sum (mu / l0)^2), L the longest box edge."""
    net = two_bond_network(8.0, (1.0, 0.5))
    assert c.force_floor(net) == pytest.approx(0.3 * EPS * 8.0 * np.sqrt(1 + 4), rel=1e-14,
                                               abs=0)
    assert c.force_floor(net, mu=2.0) == pytest.approx(0.3 * EPS * 8.0 * np.sqrt(4 + 16),
                                                      rel=1e-14, abs=0)


def test_default_ftol_follows_the_floor_only_above_1e12():
    small = two_bond_network(8.0, (1.0, 0.5))
    assert 4 * c.force_floor(small) < 1e-12
    assert c.default_ftol(small) == 1e-12
    big = two_bond_network(200.0, (0.01, 0.02))  # stiff springs in a large box
    floor = 0.3 * EPS * 200.0 * np.sqrt(100.0 ** 2 + 50.0 ** 2)
    assert 4 * floor > 1e-12
    assert c.default_ftol(big) == pytest.approx(4 * floor, rel=1e-14, abs=0)
    assert c.default_ftol(big, mu=3.0) == pytest.approx(12 * floor, rel=1e-14, abs=0)
