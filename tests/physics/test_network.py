"""Box and Network: every input check by its message, and the geometry and counts by value
(hand-computed for small boxes and networks, no generator involved)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.errors import ParameterError
from lmpfiber.physics.network import NO_FIBER


def line(n_nodes: int = 3) -> Network:
    """n nodes on a line y = 5 at x = 1, 2, ..., unit bonds, one fiber (id 4), box 10 x 10."""
    pos = np.column_stack([np.arange(1.0, n_nodes + 1), np.full(n_nodes, 5.0)])
    bonds = np.column_stack([np.arange(n_nodes - 1), np.arange(1, n_nodes)])
    return Network(pos, Box((10.0, 10.0)), bonds, np.ones(n_nodes - 1), np.full(n_nodes - 1, 4))


# -- Box: input checks --------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, message", [
    ({"lengths": (1.0,)}, "box.lengths: needs 2 or 3 entries, got 1"),
    ({"lengths": (1.0, 2.0, 3.0, 4.0)}, "box.lengths: needs 2 or 3 entries, got 4"),
    ({"lengths": (1.0, 0.0)}, r"box.lengths: must be finite and > 0, got \(1.0, 0.0\)"),
    ({"lengths": (-1.0, 2.0)}, r"box.lengths: must be finite and > 0, got \(-1.0, 2.0\)"),
    ({"lengths": (np.inf, 2.0)}, r"box.lengths: must be finite and > 0, got \(inf, 2.0\)"),
    ({"lengths": (1.0, 2.0, np.nan)}, "box.lengths: must be finite and > 0"),
    ({"lengths": (1.0, 2.0), "tilts": (0.0, 0.0)}, "box.tilts: needs 3 finite entries"),
    ({"lengths": (1.0, 2.0), "tilts": (np.nan, 0.0, 0.0)},
     r"box.tilts: needs 3 finite entries \(xy, xz, yz\), got \(nan, 0.0, 0.0\)"),
    ({"lengths": (1.0, 2.0), "tilts": (0.0, 0.5, 0.0)}, "box.tilts: xz and yz must be 0 in 2D"),
    ({"lengths": (1.0, 2.0), "tilts": (0.0, 0.0, -0.5)}, "box.tilts: xz and yz must be 0 in 2D"),
    ({"lengths": (1.0, 2.0), "origin": (0.0, 0.0, 0.0)}, "box.origin: needs 2 entries, got 3"),
    ({"lengths": (1.0, 2.0, 3.0), "origin": (0.0, 0.0)}, "box.origin: needs 3 entries, got 2"),
])
def test_box_rejects_bad_input(kwargs, message):
    with pytest.raises(ParameterError, match="^" + message) as err:
        Box(**kwargs)
    assert err.value.name == message.split(":")[0]


def test_box_normalizes_its_fields():
    box = Box([2, 3])
    assert box.lengths == (2.0, 3.0) and all(type(v) is float for v in box.lengths)
    assert box.tilts == (0.0, 0.0, 0.0) and box.origin == (0.0, 0.0)
    assert Box((2, 3, 4), [1, 0, 0], [1, 2, 3]).origin == (1.0, 2.0, 3.0)
    assert Box((2, 3)) == Box((2.0, 3.0), (0.0, 0.0, 0.0), (0.0, 0.0))
    assert Box((2, 3, 4), (1, 0.5, 0)).tilts == (1.0, 0.5, 0.0)  # 3D tilts are all allowed
    tilted = Box([2, 3], [1, 0, 0])  # lists become tuples of floats
    assert tilted.tilts == (1.0, 0.0, 0.0) and all(type(v) is float for v in tilted.tilts)
    assert type(tilted.lengths) is tuple and type(tilted.origin) is tuple


# -- Box: geometry ------------------------------------------------------------------------------
def test_box_matrix_volume_and_shear_axes():
    b2 = Box((4.0, 6.0), (1.5, 0.0, 0.0))
    np.testing.assert_array_equal(b2.matrix, [[4.0, 1.5], [0.0, 6.0]])
    assert b2.dim == 2 and b2.volume == 24.0
    assert b2.shear_tilt == 1.5 and b2.gradient_length == 6.0
    b3 = Box((4.0, 5.0, 6.0), (1.0, 2.0, 3.0))
    np.testing.assert_array_equal(b3.matrix, [[4.0, 1.0, 2.0], [0.0, 5.0, 3.0],
                                              [0.0, 0.0, 6.0]])
    assert b3.dim == 3 and b3.volume == 120.0
    assert b3.shear_tilt == 2.0 and b3.gradient_length == 6.0  # xz over Lz


def test_min_width_is_the_smallest_face_distance():
    # orthogonal: the shortest edge; tilted 2D: area / |b| with b = (xy, Ly)
    assert Box((4.0, 6.0)).min_width == pytest.approx(4.0, rel=1e-15)
    assert Box((7.0, 3.0, 5.0)).min_width == pytest.approx(3.0, rel=1e-15)
    assert Box((4.0, 6.0), (2.0, 0.0, 0.0)).min_width == pytest.approx(24 / np.sqrt(40),
                                                                       rel=1e-14)
    # 3D, tilt xz only: the x-faces are spanned by b = (0, Ly, 0), c = (xz, 0, Lz)
    lx, ly, lz, xz = 3.0, 10.0, 4.0, 3.0
    assert Box((lx, ly, lz), (0.0, xz, 0.0)).min_width == pytest.approx(
        lx * lz / np.hypot(lz, xz), rel=1e-14)


def test_with_shear_tilt_replaces_only_the_shear_tilt():
    b2 = Box((4.0, 6.0), (1.0, 0.0, 0.0), (1.0, -1.0))
    assert b2.with_shear_tilt(-2.5) == Box((4.0, 6.0), (-2.5, 0.0, 0.0), (1.0, -1.0))
    b3 = Box((4.0, 5.0, 6.0), (1.0, 2.0, 3.0), (0.5, 0.0, 0.0))
    assert b3.with_shear_tilt(-0.75) == Box((4.0, 5.0, 6.0), (1.0, -0.75, 3.0), (0.5, 0.0, 0.0))


def test_minimum_image():
    box = Box((4.0, 3.0), (1.0, 0.0, 0.0))
    vectors = np.array([[3.9, 0.0],    # one period along a: -0.1 e_x
                        [1.0, 2.9],    # one period along b = (1, 3): (0, -0.1)
                        [0.5, -0.2],   # already the minimum image
                        [-4.5, 6.1]])  # s = (-1.6333, 2.0333): minus (-2 a + 2 b)
    np.testing.assert_allclose(box.minimum_image(vectors),
                               [[-0.1, 0.0], [0.0, -0.1], [0.5, -0.2], [1.5, 0.1]], atol=1e-14)
    b3 = Box((2.0, 2.0, 2.0), (0.0, 1.0, 0.0))
    np.testing.assert_allclose(b3.minimum_image([[0.0, 0.0, 1.9]]), [[-1.0, 0.0, -0.1]],
                               atol=1e-14)


def test_wrap_maps_into_the_primary_cell():
    box = Box((4.0, 3.0), (1.0, 0.0, 0.0), (1.0, 2.0))
    pos = np.array([[1.5, 2.5], [0.0, 2.0], [6.5, 5.5], [2.0, 1.0]])
    np.testing.assert_allclose(box.wrap(pos),
                               [[1.5, 2.5], [4.0, 2.0], [1.5, 2.5], [3.0, 4.0]], atol=1e-14)
    # a coordinate a hair below the cell: s - floor(s) rounds to 1.0, which is the cell's
    # upper face, so it must come back as 0 (the lower face)
    unit = Box((1.0, 1.0))
    np.testing.assert_array_equal(unit.wrap([[-1e-17, 0.5]]), [[0.0, 0.5]])


# -- Network: input checks ----------------------------------------------------------------------
BOX = Box((10.0, 10.0))
POS = [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]


@pytest.mark.parametrize("args, message", [
    ((np.zeros((3, 3)), BOX, [[0, 1]], [1.0]),
     r"positions: must have shape \(N, 2\), got \(3, 3\)"),
    ((np.zeros(6), BOX, [[0, 1]], [1.0]), r"positions: must have shape \(N, 2\), got \(6,\)"),
    (([[1.0, 1.0], [np.nan, 1.0], [2.0, 2.0]], BOX, [[0, 1]], [1.0]), "positions: must be finite"),
    (([[1.0, 1.0], [2.0, np.inf], [2.0, 2.0]], BOX, [[0, 1]], [1.0]), "positions: must be finite"),
    ((POS, BOX, [[0, 3]], [1.0]), r"bonds: node indices must be in \[0, 2\]"),
    ((POS, BOX, [[0, 1], [-1, 2]], [1.0, 1.0]), r"bonds: node indices must be in \[0, 2\]"),
    ((POS, BOX, [[0, 1], [2, 2]], [1.0, 1.0]), "bonds: a bond cannot join a node to itself"),
    ((POS, BOX, [[0, 1], [1, 2]], [1.0]), r"rest_lengths: must have shape \(2,\), got \(1,\)"),
    ((POS, BOX, [[0, 1], [1, 2]], [1.0, 0.0]), "rest_lengths: must be finite and > 0"),
    ((POS, BOX, [[0, 1], [1, 2]], [-1.0, 1.0]), "rest_lengths: must be finite and > 0"),
    ((POS, BOX, [[0, 1], [1, 2]], [1.0, np.nan]), "rest_lengths: must be finite and > 0"),
    ((POS, BOX, [[0, 1], [1, 2]], [np.inf, 1.0]), "rest_lengths: must be finite and > 0"),
    ((POS, BOX, [[0, 1], [1, 2]], [1.0, 5.0]),
     (r"rest_lengths: bond 1 \(l0 = 5\) spans 0.500 box periods; bonds must span less than "
      r"half a period \(minimum-image convention\): use a larger box")),
    ((POS, Box((4.0, 4.0), (2.0, 0.0, 0.0)), [[0, 2]], [2.0 ** 0.5 * 2.0]),  # along (1, 1)
     r"rest_lengths: bond 0 .* spans 0.500 box periods"),
    ((POS, BOX, [[0, 1], [1, 2]], [1.0, 1.0], [0, 0, 0]),
     r"fibers: must have shape \(2,\), got \(3,\)"),
])
def test_network_rejects_bad_input(args, message):
    with pytest.raises(ParameterError, match="^" + message) as err:
        Network(*args)
    assert err.value.name == message.split(":")[0]


def test_bonds_just_under_half_a_period_are_accepted():
    net = Network(POS, BOX, [[0, 1], [1, 2]], [1.0, 4.999])
    assert net.n_bonds == 2
    # each bond's reach is its own: a long bond along the long axis of a flat box is fine
    # beside short ones across it
    Network([[1.0, 1.0], [10.0, 1.0], [1.0, 2.9]], Box((20.0, 4.0)), [[0, 1], [0, 2]],
            [9.0, 1.9])
    # in the tilted box H = [[4, 2], [0, 4]] a bond along (1, 1) reaches l0 / (4 sqrt 2)
    # periods of b
    Network(POS, Box((4.0, 4.0), (2.0, 0.0, 0.0)), [[0, 2]], [2.0 ** 0.5 * 1.999])


def test_coincident_nodes_are_no_half_period_bond():
    """A bond whose nodes coincide (prestressed, l0 > 0) has no direction: its reach is 0,
    computed without a division by its zero length."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        net = Network([[1.0, 1.0], [1.0, 1.0], [2.0, 1.0]], BOX, [[0, 1], [1, 2]], [0.5, 1.0])
    assert net.bond_lengths()[0] == 0.0


def test_integer_and_column_inputs_are_normalized():
    """Integer coordinates, int32 node indices (another tool's table), float fiber ids and
    (Nb, 1) columns of rest lengths and fiber ids are stored as the documented arrays."""
    net = Network([[1, 1], [2, 1], [2, 2]], BOX, np.array([[0, 1], [1, 2]], dtype=np.int32),
                  [[1.0], [1.0]], np.array([[3.0], [5.0]]))
    assert net.positions.dtype == np.float64 and net.bonds.dtype == np.int64
    assert net.rest_lengths.shape == (2,) and net.fibers.shape == (2,)
    assert net.fibers.dtype == np.int64
    np.testing.assert_array_equal(net.fibers, [3, 5])
    assert Network(POS, BOX, [[0, 1]], [1.0], [2.0]).fibers.dtype == np.int64


def test_network_stores_read_only_typed_arrays():
    net = Network(POS, BOX, [0, 1, 1, 2], [1, 1])  # flat bonds, integer rest lengths
    assert net.bonds.shape == (2, 2) and net.bonds.dtype == np.int64
    assert net.positions.dtype == float and net.rest_lengths.dtype == float
    assert net.fibers.dtype == np.int64
    np.testing.assert_array_equal(net.fibers, [NO_FIBER, NO_FIBER])
    assert NO_FIBER == -1
    for name in ("positions", "bonds", "rest_lengths", "fibers"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(net, name)[0] = 7
    source = np.array(POS)
    net = Network(source, BOX, [[0, 1]], [1.0])
    source[0, 0] = 9.0  # the network keeps its own copy
    assert net.positions[0, 0] == 1.0


def test_network_without_bonds():
    net = Network(POS, BOX, [], [])
    assert net.bonds.shape == (0, 2) and net.n_bonds == 0 and net.n_nodes == 3
    assert net.z == 0.0
    np.testing.assert_array_equal(net.degree(), [0, 0, 0])


# -- Network: counts ----------------------------------------------------------------------------
def test_degree_z_and_crosslink_z():
    # triangles 0-1-2 and 2-3-4 sharing node 2, a tail 4-5-6, an isolated node 7
    pos = [[1.0, 1.0], [2.0, 1.0], [1.5, 2.0], [2.5, 2.5], [1.5, 3.0], [1.5, 4.0], [1.5, 5.0],
           [8.0, 8.0]]
    bonds = [[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [4, 2], [4, 5], [5, 6]]
    net = Network(pos, BOX, bonds, np.ones(8))
    np.testing.assert_array_equal(net.degree(), [2, 2, 4, 2, 3, 2, 1, 0])
    assert (net.dim, net.n_nodes, net.n_bonds) == (2, 8, 8)
    assert net.z == pytest.approx(2 * 8 / 7, rel=1e-15)  # node 7 has no bond: not counted
    # the degree-2 nodes 0, 1, 3, 5 contracted: 2 (8 - 4) / (7 - 4)
    assert net.z_crosslinks == pytest.approx(8 / 3, rel=1e-15)
    assert net.length_density == pytest.approx(8.0 / 100.0, rel=1e-15)
    assert repr(net) == "Network(dim=2, nodes=8, bonds=8, z=2.2857, box=(10.0, 10.0))"


def test_length_density_sums_rest_lengths_not_lengths():
    net = Network(POS, Box((4.0, 5.0)), [[0, 1], [1, 2]], [0.5, 1.5])
    assert net.length_density == pytest.approx(2.0 / 20.0, rel=1e-15)


# -- Network: geometry --------------------------------------------------------------------------
def test_bond_vectors_are_minimum_images():
    box = Box((4.0, 4.0))
    net = Network([[0.5, 0.5], [3.5, 0.5], [0.5, 3.0]], box, [[0, 1], [2, 0]], [1.0, 1.5])
    np.testing.assert_allclose(net.bond_vectors(), [[-1.0, 0.0], [0.0, 1.5]], atol=1e-15)
    np.testing.assert_allclose(net.bond_lengths(), [1.0, 1.5], rtol=1e-15)
    moved = np.array([[0.5, 0.5], [3.0, 0.5], [0.5, 3.0]])
    np.testing.assert_allclose(net.bond_vectors(moved), [[-1.5, 0.0], [0.0, 1.5]], atol=1e-15)
    tilted = box.with_shear_tilt(1.0)  # bond 2 -> 0 crosses y: its image moves by b = (1, 4)
    np.testing.assert_allclose(net.bond_vectors(box=tilted), [[-1.0, 0.0], [1.0, 1.5]],
                               atol=1e-15)
    np.testing.assert_allclose(net.bond_lengths(box=tilted), [1.0, np.hypot(1.0, 1.5)],
                               rtol=1e-15)


def test_angles_of_fibers_with_bonds_in_any_orientation():
    # fiber 7: 0-1-2-3 with bonds stored as (1, 0), (1, 2), (3, 2); fiber 2: 4-5-6; bond 5-1
    # of no fiber; the fibers cross no node twice
    pos = [[1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [4.0, 1.0], [2.0, 3.0], [2.0, 4.0], [2.0, 5.0]]
    bonds = [[1, 0], [5, 1], [4, 5], [1, 2], [6, 5], [3, 2]]
    fibers = [7, NO_FIBER, 2, 7, 2, 7]
    net = Network(pos, BOX, bonds, np.ones(6) * 0.9, fibers)
    # ordered by (fiber, shared node): fiber 2 at node 5, fiber 7 at nodes 1 and 2
    np.testing.assert_array_equal(net.angle_bonds(), [[2, 4], [0, 3], [3, 5]])
    np.testing.assert_array_equal(net.angles(), [[4, 5, 6], [0, 1, 2], [1, 2, 3]])
    assert net.angles().dtype.kind == "i"
    nofib = Network(pos, BOX, bonds, np.ones(6))
    assert nofib.angle_bonds().shape == (0, 2) and nofib.angles().shape == (0, 3)


def test_a_fiber_through_a_node_twice_is_refused():
    pos = [[1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [2.0, 2.0]]
    net = Network(pos, BOX, [[0, 1], [1, 2], [1, 3]], np.ones(3), [0, 0, 0])
    with pytest.raises(ParameterError, match="^fibers: a fiber passes a node more than once"):
        net.angles()
    # two fibers through one node are two crossings, not an error
    net = Network(pos, BOX, [[0, 1], [1, 2], [1, 3]], np.ones(3), [0, 0, 1])
    np.testing.assert_array_equal(net.angles(), [[0, 1, 2]])


# -- Network: derived networks and equality -----------------------------------------------------
def test_subset_drops_unbonded_nodes_and_renumbers():
    pos = [[1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [4.0, 1.0]]
    net = Network(pos, BOX, [[0, 1], [1, 2], [2, 3]], [1.0, 1.1, 1.2], [3, 3, 5])
    sub = net.subset([False, True, True])
    np.testing.assert_array_equal(sub.positions, [[2.0, 1.0], [3.0, 1.0], [4.0, 1.0]])
    np.testing.assert_array_equal(sub.bonds, [[0, 1], [1, 2]])
    np.testing.assert_array_equal(sub.rest_lengths, [1.1, 1.2])
    np.testing.assert_array_equal(sub.fibers, [3, 5])
    assert sub.box == net.box
    sub = net.subset(np.array([1, 0, 1]))  # any truthy mask
    np.testing.assert_array_equal(sub.bonds, [[0, 1], [2, 3]])
    with pytest.raises(ParameterError, match=r"^keep_bonds: must have shape \(3,\)"):
        net.subset([True, False])


def test_with_positions_keeps_the_topology():
    net = line(3)
    moved = net.with_positions(net.positions + 0.25)
    np.testing.assert_array_equal(moved.positions, net.positions + 0.25)
    assert moved.box == net.box
    for name in ("bonds", "rest_lengths", "fibers"):
        np.testing.assert_array_equal(getattr(moved, name), getattr(net, name))
    other = net.with_positions(net.positions, Box((12.0, 10.0)))
    assert other.box == Box((12.0, 10.0)) and other != net


def test_equality_compares_every_field():
    net = line(3)
    assert net == line(3) and net is not line(3)
    assert (net == "a network") is False
    pos = np.array(net.positions)
    pos[1, 0] += 1e-12
    changed = [
        Network(pos, net.box, net.bonds, net.rest_lengths, net.fibers),
        Network(net.positions, Box((10.0, 11.0)), net.bonds, net.rest_lengths, net.fibers),
        Network(net.positions, net.box, [[0, 1], [0, 2]], [1.0, 2.0], net.fibers),
        Network(net.positions, net.box, net.bonds, [1.0, 1.5], net.fibers),
        Network(net.positions, net.box, net.bonds, net.rest_lengths, [4, 5]),
        Network(net.positions[:2], net.box, [[0, 1]], [1.0], [4]),
    ]
    for other in changed:
        assert net != other and other != net
