"""Property tests (hypothesis) of the reference energy: for any prestressed network, the
gradient of the bond and bending energies and the stress equal central finite differences of
the energy (paper Eqs. 1 and 3)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lmpfiber.engines.reference.bending import (bending_energy, bending_gradient,
                                                bending_stress, deflections)
from lmpfiber.physics.conventions import VOIGT
from lmpfiber.physics.energy import energy, gradient, stress

from networks import deformed, random_network

CASES = dict(dim=st.sampled_from([2, 3]), seed=st.integers(0, 2**32 - 1),
             mu=st.floats(0.1, 10.0), jitter=st.floats(0.0, 0.3))
PAIRS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def _network(dim: int, seed: int, jitter: float):
    net = random_network(dim, seed % 1000)
    rng = np.random.default_rng(seed)
    return net, net.positions + jitter * rng.uniform(-0.1, 0.1, net.positions.shape)


def _fd_gradient(f, x: np.ndarray, h: float) -> np.ndarray:
    out = np.zeros(x.size)
    for k in range(x.size):
        dx = np.zeros(x.size)
        dx[k] = h
        out[k] = (f(x + dx.reshape(x.shape)) - f(x - dx.reshape(x.shape))) / (2 * h)
    return out.reshape(x.shape)


def _fd_stress(f, x: np.ndarray, box, h: float) -> np.ndarray:
    """(1/V) dE/d eps of x -> (1 + eps e_a e_b^T) x, Voigt order."""
    out = np.zeros(6)
    for k, name in enumerate(VOIGT):
        a, b = PAIRS[name]
        if b < box.dim:
            out[k] = (f(*deformed(x, box, a, b, h)) - f(*deformed(x, box, a, b, -h))) \
                / (2 * h * box.volume)
    return out


@settings(max_examples=12, deadline=None)
@given(**CASES)
def test_bond_gradient_and_stress_are_finite_differences(dim, seed, mu, jitter):
    net, x = _network(dim, seed, jitter)
    args = (net.bonds, net.rest_lengths, mu)
    g = gradient(x, net.box, *args)
    fd = _fd_gradient(lambda y: energy(y, net.box, *args), x, 1e-6)
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-7 * mu)
    fd_s = _fd_stress(lambda y, box: energy(y, box, *args), x, net.box, 1e-6)
    np.testing.assert_allclose(stress(x, net.box, *args), fd_s, rtol=1e-6, atol=1e-8 * mu)


def _triplets(net, x: np.ndarray, seed: int) -> np.ndarray:
    """Pairs of bonds sharing a node, as (i, j, k), bent by 0.2 to pi - 0.2 (away from the
    deflection's branch points)."""
    rows = [(a, j, b) for j in range(net.n_nodes)
            for a in net.bonds[(net.bonds == j).any(axis=1)].ravel() if a != j
            for b in net.bonds[(net.bonds == j).any(axis=1)].ravel() if b != j and b > a]
    rows = np.array(rows, dtype=np.int64).reshape(-1, 3)
    phi = np.abs(deflections(x, net.box, rows))
    rows = rows[(phi > 0.2) & (phi < np.pi - 0.2)]
    return rows[np.random.default_rng(seed).permutation(len(rows))[:25]]


@settings(max_examples=12, deadline=None)
@given(**CASES)
def test_bending_gradient_and_stress_are_finite_differences(dim, seed, mu, jitter):
    net, x = _network(dim, seed, jitter)
    triplets = _triplets(net, x, seed)
    k = mu * np.random.default_rng(seed).uniform(0.5, 2.0, len(triplets))
    g = bending_gradient(x, net.box, triplets, k)
    fd = _fd_gradient(lambda y: bending_energy(y, net.box, triplets, k), x, 1e-6)
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-7 * mu)
    fd_s = _fd_stress(lambda y, box: bending_energy(y, box, triplets, k), x, net.box, 1e-6)
    np.testing.assert_allclose(bending_stress(x, net.box, triplets, k), fd_s, rtol=1e-6,
                               atol=1e-8 * mu)
