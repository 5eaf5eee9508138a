"""Tests of the network generators: triangular lattice, phantomization, cutting, dilution,
fiber-chain merging."""


import numpy as np
import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.models import MODELS, dilute, generate, merge_collinear, prune_dangling, triangular
from lmpfiber.physics.network import Box, Network

W_PHANTOM = 30  # phantomization chains bonds longer than half the box for small W


def fiber_bond_counts(net: Network) -> np.ndarray:
    return np.bincount(net.fibers)


def assert_stress_free(net: Network) -> None:
    np.testing.assert_allclose(net.bond_lengths(), net.rest_lengths, rtol=0, atol=1e-12)


@pytest.mark.parametrize("W", [4, 6, 12])
def test_full_lattice(W):
    net = triangular(W=W, seed=0, cut=False)
    assert net.n_nodes == W * W
    assert net.n_bonds == 3 * W * W
    assert net.z == 6.0
    assert (net.degree() == 6).all()
    assert (net.fibers >= 0).all()
    counts = fiber_bond_counts(net)
    assert len(counts) == 3 * W and (counts == W).all()
    assert (net.rest_lengths == 1.0).all()
    assert_stress_free(net)
    assert net.box.lengths == pytest.approx((W, W * np.sqrt(3) / 2), rel=1e-15)


def test_fiber_lines_are_straight():
    net = triangular(W=8, seed=3, cut=False)
    vec = net.bond_vectors()
    angle = np.mod(np.round(np.degrees(np.arctan2(vec[:, 1], vec[:, 0]))), 180)
    for f in range(3 * 8):
        assert len(np.unique(angle[net.fibers == f])) == 1
    # horizontal fibers are rings, inclined ones are open: 3W^2 - 2W angles
    assert len(net.angles()) == 3 * 64 - 2 * 8


@pytest.mark.parametrize("phantom, W", [(False, 12), (True, W_PHANTOM)])
def test_cut_removes_one_bond_per_fiber(phantom, W):
    full = triangular(W=W, seed=2, cut=False, phantom=phantom)
    cut = triangular(W=W, seed=2, cut=True, phantom=phantom)
    np.testing.assert_array_equal(fiber_bond_counts(cut), fiber_bond_counts(full) - 1)
    assert cut.n_bonds == full.n_bonds - 3 * W
    assert cut.degree().min() >= 2
    assert_stress_free(cut)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_phantom_full_lattice(seed):
    W = W_PHANTOM
    net = triangular(W=W, seed=seed, cut=False, phantom=True)
    assert net.n_nodes == W * W
    assert net.n_bonds == 2 * W * W
    assert net.z == 4.0
    assert net.degree().max() <= 4
    assert (net.fibers >= 0).all() and len(np.unique(net.fibers)) == 3 * W
    assert (net.rest_lengths == np.round(net.rest_lengths)).all()
    assert net.rest_lengths.max() > 1
    # every fiber still spans W lattice spacings
    np.testing.assert_array_equal(np.bincount(net.fibers, weights=net.rest_lengths), W)
    assert_stress_free(net)


def test_phantom_too_small_names_w():
    with pytest.raises(ParameterError) as err:
        triangular(W=4, seed=0, phantom=True)
    assert err.value.name == "W" and "larger W" in str(err.value)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("W, phantom", [(12, False), (20, False), (W_PHANTOM, True)])
def test_diluted_reaches_target(W, phantom, seed):
    net = triangular(W=W, z=3.3, seed=seed, phantom=phantom)
    assert abs(net.z - 3.3) <= 2 / net.n_nodes
    assert net.degree().min() >= 2
    assert_stress_free(net)


def test_dilution_large_network():
    """(Its generation time is measured by benchmarks/generation_time.py.)"""
    net = triangular(W=100, z=3.3, seed=1)
    assert abs(net.z - 3.3) <= 2 / net.n_nodes
    assert net.degree().min() >= 2


def test_reproducible():
    a = triangular(W=12, z=3.3, seed=7)
    b = triangular(W=12, z=3.3, seed=7)
    c = triangular(W=12, z=3.3, seed=8)
    assert a == b
    assert a != c
    assert triangular(W=W_PHANTOM, seed=1, phantom=True) == \
        triangular(W=W_PHANTOM, seed=1, phantom=True)


@pytest.mark.parametrize("W", [2, 3, 5, 0, -4, 4.0, True])
def test_bad_w(W):
    with pytest.raises(ParameterError) as err:
        triangular(W=W, seed=0)
    assert err.value.name == "W"


@pytest.mark.parametrize("z", [0, 7, -1, 5.9, float("nan")])
def test_bad_z(z):
    with pytest.raises(ParameterError) as err:
        triangular(W=12, z=z, seed=0)  # z_max = 6 - 6/W = 5.5 after the cut
    assert err.value.name == "z" and "(2, 5.5]" in str(err.value)


def test_z_max_allowed():
    net = triangular(W=12, z=6.0, seed=0, cut=False)
    assert net == triangular(W=12, seed=0, cut=False)


def test_generate_registry():
    assert MODELS["triangular"].generator is triangular
    assert generate("triangular", W=8, seed=1, z=4) == triangular(W=8, seed=1, z=4)
    with pytest.raises(ParameterError) as err:
        generate("nope", W=8, seed=1)
    assert err.value.name == "model" and "triangular" in str(err.value)


def tiny(bonds, n_nodes=None):
    bonds = np.array(bonds)
    n = bonds.max() + 1 if n_nodes is None else n_nodes
    positions = np.stack([np.arange(n) % 4, np.arange(n) // 4], axis=1) * 1.0 + 1.0
    return Network(positions, Box((20.0, 20.0)), bonds, np.ones(len(bonds)))


def test_prune_triangle_with_tail():
    # triangle 0-1-2, tail 2-3-4-5, an isolated bond 6-7 and an unbonded node 8
    net = tiny([[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [4, 5], [6, 7]], n_nodes=9)
    pruned = prune_dangling(net)
    assert pruned.n_nodes == 3 and pruned.n_bonds == 3
    np.testing.assert_array_equal(pruned.positions, net.positions[:3])
    np.testing.assert_array_equal(pruned.bonds, [[0, 1], [1, 2], [2, 0]])
    assert pruned.z == 2.0


def test_prune_chain_vanishes():
    pruned = prune_dangling(tiny([[0, 1], [1, 2], [2, 3]]))
    assert pruned.n_nodes == 0 and pruned.n_bonds == 0


def test_prune_two_triangles_with_tail():
    # two triangles sharing node 2, joined by a tail 4-5 off node 4: only the tail goes
    net = tiny([[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [4, 2], [4, 5]])
    assert prune_dangling(net).n_bonds == 6


def test_dilute_errors():
    # two triangles sharing node 2: z = 12/5 = 2.4
    net = tiny([[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [4, 2]])
    rng = np.random.default_rng(0)
    for z in (0, -1, 0.5, 2.0, 2.5):  # z <= 2: no network without dangling bonds, or loops
        with pytest.raises(ParameterError, match=r"\(2, 2\.4\]") as err:
            dilute(net, z=z, rng=rng)
        assert err.value.name == "z"
    # every removal cascades to a single triangle (z = 2, within one bond of 2.1) or nothing
    assert dilute(net, z=2.1, rng=rng).n_bonds == 3
    assert dilute(net, z=2.4, rng=rng) == net


def test_dilute_prunes_input_first():
    net = tiny([[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [4, 2], [4, 5]])
    out = dilute(net, z=2.4, rng=np.random.default_rng(0))
    assert out.n_bonds == 6 and out.degree().min() >= 2


def test_merge_collinear_chain_only():
    # quadrilateral 0-1-2-3: node 1 sits inside straight fiber 0 (bonds 0-1, 1-2); nodes 0, 2, 3
    # have degree 2 too but join two fibers at an angle (kinks), so only node 1 is merged
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [3.0, 2.0]]) + 1.0
    net = Network(pos, Box((20.0, 20.0)), [[0, 1], [1, 2], [2, 3], [3, 0]],
                  [1.0, 2.0, 2.0, np.sqrt(13.0)], [0, 0, 1, 2])
    merged = merge_collinear(net)
    np.testing.assert_array_equal(merged.positions, pos[[0, 2, 3]])
    assert sorted(map(sorted, merged.bonds.tolist())) == [[0, 1], [0, 2], [1, 2]]
    np.testing.assert_allclose(merged.rest_lengths.sum(), net.rest_lengths.sum(), rtol=1e-15)
    assert 3.0 in merged.rest_lengths.tolist() and merged.fibers.tolist().count(0) == 1
    assert_stress_free(merged)
    assert merge_collinear(merged) is merged
    # a kinked fiber (0.02 rad at node 1) is not a chain: the merged bond would be prestressed
    bent = net.with_positions(pos + [[0.0, 0.0], [0.0, 0.01], [0.0, 0.0], [0.0, 0.0]])
    kinked = Network(bent.positions, bent.box, bent.bonds, bent.bond_lengths(), bent.fibers)
    assert merge_collinear(kinked) is kinked


def test_merge_collinear_refuses_ring():
    # one straight fiber closed through the periodic box, every node of degree 2
    net = Network([[0.5, 1.0], [1.5, 1.0], [2.5, 1.0]], Box((3.0, 20.0)),
                  [[0, 1], [1, 2], [2, 0]], [1.0, 1.0, 1.0], [0, 0, 0])
    with pytest.raises(ParameterError) as err:
        merge_collinear(net)
    assert err.value.name == "fibers"


def test_triangular_keeps_degree_two_nodes():
    # the lattice z convention counts every node: dilution leaves straight-through nodes as they are
    net = triangular(W=12, z=3.3, seed=1)
    assert merge_collinear(net).n_nodes < net.n_nodes


def test_length_density_of_the_full_triangular_lattice():
    # 3 unit bonds per node, sqrt(3)/2 area per node: rho = 2 sqrt(3)
    net = triangular(W=8, seed=0, cut=False)
    assert net.length_density == pytest.approx(2 * np.sqrt(3), rel=1e-12)


def test_prune_after_cuts_to_z_then_prunes():
    """dilute(prune_after=True) is the paper's order: bonds cut in the random order until
    2 Nb / N reaches z (the nearer state around it), then the dangling cascade pruned; the same
    network as an independent implementation of that order, with z above the target."""
    from lmpfiber.models import dilute, prune_dangling
    start = triangular(W=30, seed=2)  # cut, undiluted: no dangling bond
    net = dilute(start, z=3.3, rng=np.random.default_rng(5), prune_after=True)
    keep = np.ones(start.n_bonds, dtype=bool)
    deg = start.degree().astype(int)
    z_of = lambda: 2 * keep.sum() / (deg > 0).sum()  # noqa: E731
    for b in np.random.default_rng(5).permutation(start.n_bonds):
        before = z_of()
        keep[b] = False
        np.subtract.at(deg, start.bonds[b], 1)
        if z_of() <= 3.3:
            if 3.3 - z_of() > before - 3.3:
                keep[b] = True
            break
    assert net == prune_dangling(start.subset(keep))
    assert (net.degree() != 1).all() and 3.35 < net.z < 3.5
    assert triangular(W=30, z=3.3, seed=2) == triangular(W=30, z=3.3, seed=2, prune_after=False)
