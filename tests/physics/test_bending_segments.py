"""Bending with unequal segments, against values that share no code with lmpfiber's bending:
hand-computed triplets and rest lengths l_ijk,0 = (l_ij,0 + l_jk,0) / 2, and the energy of a
Mikado network (fibers of uneven segments) from a fiber walk written here."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.engines.lammps.driver import LammpsState
from lmpfiber.engines.reference import bending_energy
from lmpfiber.errors import ParameterError
from lmpfiber.models import mikado
from lmpfiber.physics.bending import bending_triplets, reduced_kappa

KAPPA = 0.3  # energy x length


def uneven_fibers() -> Network:
    """Fiber 3 along x with segments 1, 3, 0.5 (nodes 0-1-2-3), fiber 1 along y with
    segments 2, 0.25 (nodes 4-5-6), a bond of no fiber (0-4); box 20 x 20."""
    pos = [[1.0, 5.0], [2.0, 5.0], [5.0, 5.0], [5.5, 5.0],
           [1.0, 7.0], [1.0, 9.0], [1.0, 9.25]]
    bonds = [[2, 1], [5, 4], [0, 1], [2, 3], [0, 4], [5, 6]]
    rest = [3.0, 2.0, 1.0, 0.5, 2.0, 0.25]
    return Network(pos, Box((20.0, 20.0)), bonds, rest, [3, 1, 3, 3, -1, 1])


def test_triplets_and_their_rest_lengths_by_hand():
    triplets, l_ijk = bending_triplets(uneven_fibers())
    found = {tuple(t) if t[0] < t[2] else tuple(t[::-1]): l for t, l in zip(triplets, l_ijk)}
    assert found == {(4, 5, 6): pytest.approx((2.0 + 0.25) / 2, rel=1e-15),
                     (0, 1, 2): pytest.approx((1.0 + 3.0) / 2, rel=1e-15),
                     (1, 2, 3): pytest.approx((3.0 + 0.5) / 2, rel=1e-15)}


def test_reduced_kappa():
    assert reduced_kappa(2e-3) == 2e-3
    assert reduced_kappa(2e-3, mu=2.0, l0=0.5) == pytest.approx(4e-3, rel=1e-15)


@pytest.mark.parametrize("phi", [1e-3, 0.2])
def test_lammps_energy_and_forces_of_an_uneven_triplet(phi):
    """Segments 1 (i-j) and 3 (j-k), deflection phi at j: E = kappa/2 phi^2 / 2, and the
    forces on the end nodes are dE/dphi over their distance from j."""
    pos0 = np.array([[1.0, 5.0], [2.0, 5.0], [5.0, 5.0]])
    net = Network(pos0, Box((20.0, 20.0)), [[0, 1], [1, 2]], [1.0, 3.0], [0, 0])
    bent = pos0.copy()
    bent[2] = [2.0 + 3.0 * np.cos(phi), 5.0 + 3.0 * np.sin(phi)]  # both bonds at rest length
    l_ijk = 2.0
    with LammpsShear(net, kappa=KAPPA) as sim:
        sim.restore_state(LammpsState(0.0, 0.0, bent))
        e, _, f = sim.evaluate()
    assert e == pytest.approx(0.5 * KAPPA * phi ** 2 / l_ijk, rel=1e-6)
    torque = KAPPA * phi / l_ijk  # dE/dphi
    assert np.linalg.norm(f[0]) == pytest.approx(torque / 1.0, rel=1e-6)
    assert np.linalg.norm(f[2]) == pytest.approx(torque / 3.0, rel=1e-6)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-12)


# -- Mikado: an independent energy ---------------------------------------------------------------
def fiber_chains(net: Network) -> list[list[int]]:
    """The node sequence of every fiber, by walking its bonds from an end (no Network.angles)."""
    links: dict[int, dict[int, list[int]]] = defaultdict(lambda: defaultdict(list))
    for (i, j), fiber in zip(net.bonds.tolist(), net.fibers.tolist()):
        if fiber >= 0:
            links[fiber][i].append(j)
            links[fiber][j].append(i)
    chains = []
    for adjacency in links.values():
        assert all(len(nb) <= 2 for nb in adjacency.values())
        seen: set[int] = set()
        for end in (n for n, nb in adjacency.items() if len(nb) == 1):
            if end in seen:
                continue
            chain = [end]
            while len(chain) == 1 or len(adjacency[chain[-1]]) == 2:
                chain.append(next(n for n in adjacency[chain[-1]] if n not in chain[-2:]))
            seen.update(chain)
            chains.append(chain)
        assert seen == set(adjacency)  # no closed loops
    return chains


def independent_energy(net: Network, pos: np.ndarray, box: Box, kappa: float,
                       mu: float = 1.0) -> float:
    """mu/2 sum (l - l0)^2 / l0 + kappa/2 sum phi^2 / ((l_a0 + l_b0) / 2), written out."""
    rest = {frozenset(b): l0 for b, l0 in zip(net.bonds.tolist(), net.rest_lengths)}
    h = box.matrix
    hinv = np.linalg.inv(h)

    def vector(i: int, j: int) -> np.ndarray:
        d = pos[j] - pos[i]
        return d - h @ np.round(hinv @ d)

    stretch = sum(0.5 * mu * (np.linalg.norm(vector(i, j)) - rest[frozenset((i, j))]) ** 2
                  / rest[frozenset((i, j))] for i, j in net.bonds.tolist())
    bend = 0.0
    for chain in fiber_chains(net):
        for i, j, k in zip(chain, chain[1:], chain[2:]):
            a, b = vector(i, j), vector(j, k)
            phi = np.arctan2(abs(a[0] * b[1] - a[1] * b[0]), a @ b)  # angle between bonds
            bend += 0.5 * kappa * phi ** 2 / (0.5 * (rest[frozenset((i, j))]
                                                     + rest[frozenset((j, k))]))
    return float(stretch + bend)


@pytest.fixture(scope="module")
def mikado14():
    return mikado(W=14, seed=2)


def test_mikado_segments_are_uneven(mikado14):
    triplets, _ = bending_triplets(mikado14)
    pairs = mikado14.angle_bonds()
    l0 = mikado14.rest_lengths[pairs]
    assert (np.abs(l0[:, 0] - l0[:, 1]) > 0.5 * l0.mean(axis=1)).mean() > 0.3
    assert len(triplets) == sum(len(c) - 2 for c in fiber_chains(mikado14))


def bent_and_sheared(net: Network, gamma: float, amplitude: float = 0.3
                     ) -> tuple[np.ndarray, Box]:
    """Positions displaced by the smooth periodic field u = A (sin 2 pi y/W, sin 2 pi x/W),
    which bends the fibers (an affine shear alone keeps them straight), then sheared
    affinely to ``gamma``, and the sheared box."""
    W = net.box.lengths[0]
    x, y = net.positions.T
    q = 2 * np.pi / W
    pos = net.positions + amplitude * np.column_stack([np.sin(q * y), np.sin(q * x)])
    pos[:, 0] += gamma * pos[:, 1]
    return pos, net.box.with_shear_tilt(gamma * net.box.lengths[1])


@pytest.mark.parametrize("gamma", [0.0, 0.04, -0.1])
def test_mikado_energy_of_bent_fibers(mikado14, gamma):
    """LAMMPS (its cosine series) and the reference engine's exact bending at the same bent
    positions, against the independent fiber walk; the bending part alone to 2e-6."""
    net, kappa = mikado14, 0.05
    pos, box = bent_and_sheared(net, gamma)
    central = independent_energy(net, pos, box, 0.0)
    bending = independent_energy(net, pos, box, kappa) - central
    assert bending > 1e-3 and central > 1e-3  # both terms count
    energies = {}
    for k in (0.0, kappa):
        with LammpsShear(net, kappa=k) as sim:
            sim.restore_state(LammpsState(gamma, box.shear_tilt, pos))
            energies[k] = sim.evaluate()[0]
    assert energies[0.0] == pytest.approx(central, rel=1e-12)
    assert energies[kappa] - energies[0.0] == pytest.approx(bending, rel=2e-6)
    triplets, l_ijk = bending_triplets(net)
    assert bending_energy(pos, box, triplets, kappa / l_ijk) == pytest.approx(bending,
                                                                              rel=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_straightness_is_checked_to_1e_8_rad(dim):
    """A fiber bent at rest by 1e-7 rad is refused (2D and 3D, bent out of the xy plane in
    3D), by 1e-9 rad accepted; the message gives the largest deflection."""
    def fiber(phi: float) -> Network:
        end = [2.0 + np.cos(phi), 5.0, 5.0 + np.sin(phi)] if dim == 3 else \
            [2.0 + np.cos(phi), 5.0 + np.sin(phi)]
        pos = np.array([[1.0, 5.0, 5.0][:dim], [2.0, 5.0, 5.0][:dim], end])
        return Network(pos, Box((10.0,) * dim), [[0, 1], [1, 2]], [1.0, 1.0], [0, 0])

    triplets, l_ijk = bending_triplets(fiber(1e-9))
    np.testing.assert_array_equal(triplets, [[0, 1, 2]])
    assert l_ijk.tolist() == [1.0]
    with pytest.raises(ParameterError, match=r"^kappa: fibers must be straight at rest for "
                                             r"bending; largest rest deflection 1e-07 rad$"):
        bending_triplets(fiber(1e-7))
    with pytest.raises(ParameterError, match=r"largest rest deflection 0\.3 rad$"):
        bending_triplets(fiber(0.3))


def test_a_network_without_fibers_has_no_bending():
    net = Network([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]], Box((10.0, 10.0)), [[0, 1], [1, 2]],
                  [1.0, 1.0])
    with pytest.raises(ParameterError, match=r"^kappa: bending needs fibers, and this network "
                                             r"has none \(Voronoi and packing networks have no "
                                             r"fibers\): use kappa = 0$"):
        bending_triplets(net)


def test_the_largest_deflection_is_per_triplet_in_3d():
    """Two fibers in 3D: one bent by 0.3 rad out of plane, one straight with short segments;
    the message names 0.3 rad (each triplet's own |a x b|)."""
    pos = [[1.0, 1.0, 1.0], [2.0, 1.0, 1.0], [2.0 + np.cos(0.3), 1.0, 1.0 + np.sin(0.3)],
           [1.0, 5.0, 5.0], [1.1, 5.0, 5.0], [1.2, 5.0, 5.0]]
    net = Network(pos, Box((10.0, 10.0, 10.0)), [[0, 1], [1, 2], [3, 4], [4, 5]],
                  [1.0, 1.0, 0.1, 0.1], [0, 0, 1, 1])
    with pytest.raises(ParameterError, match=r"largest rest deflection 0\.3 rad$"):
        bending_triplets(net)
