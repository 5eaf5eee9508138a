"""Observables on hand-built networks where tensions, psi, M_k and dGamma are known exactly."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.observables.forces import (
    bond_tensions,
    force_histogram,
    force_moments,
    participation,
)
from lmpfiber.observables.nonaffinity import differential_nonaffinity, nonaffine_displacements
from lmpfiber.physics.network import Box, Network
from lmpfiber.physics.shear import strained_box

BOX = Box((10.0, 8.0))


def pairs(lengths: list[float], rest: float = 1.0) -> tuple[Network, np.ndarray]:
    """Independent bonds k = (2k, 2k+1) along x at height y = k, the last one across the
    periodic x boundary; returns the network at rest and positions giving ``lengths``."""
    n = len(lengths)
    start = np.array([[1.0 if k < n - 1 else 9.6, float(k)] for k in range(n)])
    rest_pos = np.concatenate([start, start + [rest, 0.0]])
    net = Network(BOX.wrap(rest_pos), BOX, [(k, n + k) for k in range(n)], [rest] * n)
    stretched = np.concatenate([start, start + np.c_[lengths, np.zeros(n)]])
    return net, BOX.wrap(stretched)


def test_tensions_signs_units_and_periodic_bond():
    net, pos = pairs([1.0, 1.5, 0.5, 1.25])
    f = bond_tensions(net, pos, BOX, mu=2.0)
    np.testing.assert_allclose(f, [0.0, 1.0, -1.0, 0.5], atol=1e-14)  # mu (l - l0) / l0
    assert pos[3, 0] > 9 and pos[7, 0] < 1  # the last bond is split by the boundary


def test_participation_moments_histogram_exact():
    net, pos = pairs([1.0, 1.0, 1.5, 0.5])
    f = bond_tensions(net, pos, BOX)                          # 0, 0, 0.5, -0.5
    assert participation(f) == 0.5
    assert force_moments(f) == pytest.approx({1: 0.25, 2: 0.125, 3: 0.0625}, rel=1e-14)
    edges, density = force_histogram(f, bins=4, span=3.0)      # f/<|f|> = 0, 0, 2, -2
    np.testing.assert_allclose(edges, [-3, -1.5, 0, 1.5, 3])
    np.testing.assert_allclose(density, np.array([1, 0, 2, 1]) / (4 * 1.5))
    assert np.sum(density * np.diff(edges)) == pytest.approx(1.0)


def test_participation_tolerance_is_relative_to_mean():
    f = np.array([1.0, -1.0, 1e-6, 0.0])                      # <|f|> = 0.50000025
    assert participation(f) == 0.5                             # 1e-6 < 1e-3 <|f|>
    assert participation(f, rel_tol=1e-7) == 0.75
    assert participation(1e-3 * f) == 0.5                      # scale free
    assert participation(np.zeros(3)) == 0.0
    assert participation(np.array([])) == 0.0
    with pytest.raises(ParameterError, match="^rel_tol:"):
        participation(f, rel_tol=-1.0)


def test_strained_box_wraps_tilt_by_whole_periods():
    box = strained_box(Box((4.0, 2.0)), 1.5)                   # tilt 3 -> 3 - 4
    assert box.tilts == (-1.0, 0.0, 0.0)
    assert strained_box(Box((4.0, 2.0)), -0.25).tilts == (-0.5, 0.0, 0.0)
    box3 = strained_box(Box((4.0, 4.0, 2.0)), 0.75)           # 3D: xz over Lz
    assert box3.tilts == (0.0, 1.5, 0.0)


@pytest.mark.parametrize("gamma0, dgamma", [(0.0, 1e-3), (0.55, 0.2), (-0.3, -0.05)])
def test_nonaffine_field_recovered_through_wrapping_and_flips(gamma0, dgamma):
    rng = np.random.default_rng(4)
    box0 = Box((6.0, 5.0))
    box_a, box_b = strained_box(box0, gamma0), strained_box(box0, gamma0 + dgamma)
    start = box_a.wrap(rng.uniform(0, 5, (30, 2)))
    u = rng.normal(scale=0.05, size=(30, 2))
    u -= u.mean(axis=0)
    end = start.copy()
    end[:, 0] += dgamma * start[:, 1]
    end = box_b.wrap(end + u + [0.3, -0.2])                   # plus a rigid translation
    got = nonaffine_displacements(start, end, box_b, dgamma)
    np.testing.assert_allclose(got, u, atol=1e-12)
    expected = np.mean(np.sum(u ** 2, axis=1)) / (1.3 * dgamma) ** 2
    assert differential_nonaffinity(got, dgamma, 1.3) == pytest.approx(expected, rel=1e-10)


def test_nonaffine_3d_moves_x_along_z():
    box = Box((4.0, 4.0, 4.0))
    start = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 2.0], [2.0, 3.0, 1.0]])
    end = start.copy()
    end[:, 0] += 0.1 * start[:, 2]                             # exactly affine
    got = nonaffine_displacements(start, end, strained_box(box, 0.1), 0.1)
    np.testing.assert_allclose(got, 0.0, atol=1e-14)
    end[0, 1] += 0.3                                           # one node moves along y
    got = nonaffine_displacements(start, end, strained_box(box, 0.1), 0.1)
    np.testing.assert_allclose(got[:, 1], [0.2, -0.1, -0.1], atol=1e-14)
    assert differential_nonaffinity(got, 0.1, 1.0) == pytest.approx(0.06 / 3 / 0.01)


def test_nonaffine_rejects_bad_input():
    box = Box((4.0, 4.0))
    with pytest.raises(ParameterError, match="^end:"):
        nonaffine_displacements(np.zeros((3, 2)), np.zeros((2, 2)), box, 0.1)
    with pytest.raises(ParameterError, match="^dgamma:"):
        differential_nonaffinity(np.zeros((3, 2)), 0.0, 1.0)
    with pytest.raises(ParameterError, match="^length:"):
        differential_nonaffinity(np.zeros((3, 2)), 0.1, 0.0)
    with pytest.raises(ParameterError, match="^bins:"):
        force_histogram(np.ones(3), bins=0)
