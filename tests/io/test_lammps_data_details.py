"""Data files, the details: the exact-length comment, bending sections by value, fiber
comments, atom and bond ordering, dimension inference, files that are not text."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber import Box, DataFileError, Network, ParameterError
from lmpfiber.io import read_data, write_data
from lmpfiber.physics.bending import TERMS_PER_ANGLE, lammps_angle_coeffs

HEADER = """title
# lmpfiber dimension {dim}

2 atoms
1 bonds
1 atom types
1 bond types

{x}
0.0 4.0 ylo yhi
-0.5 0.5 zlo zhi

Bond Coeffs

1 0.5 1.0

Atoms

1 1 1 0.5 1.0 0.0
2 1 1 1.5 1.0 0.0

Bonds

1 1 1 2 # fiber 7
"""


@pytest.mark.parametrize("x, length", [
    ("0.7 8.2 xlo xhi # length 7.5", 7.5),  # exact: 0.7 + 7.5 == 8.2
    ("0.7 8.2 xlo xhi", 8.2 - 0.7),
    ("0.7 8.2 xlo xhi # length 7.4", 8.2 - 0.7),  # not the edge: ignored
    ("0.7 8.2 xlo xhi # a comment", 8.2 - 0.7),
])
def test_the_length_comment_is_used_only_when_exact(x, length, tmp_path):
    assert 8.2 - 0.7 != 7.5 and 0.7 + 7.5 == 8.2
    path = tmp_path / "n.data"
    path.write_text(HEADER.format(dim=2, x=x).replace(" 0.5 1.0 0.0\n", " 0.8 1.0 0.0\n"))
    assert read_data(path).box.lengths[0] == length


def test_fiber_comment_and_dimension(tmp_path):
    path = tmp_path / "n.data"
    path.write_text(HEADER.format(dim=3, x="0.0 4.0 xlo xhi"))
    net = read_data(path)
    assert net.dim == 3 and net.fibers.tolist() == [7]  # the recorded dimension wins
    path.write_text(HEADER.format(dim=2, x="0.0 4.0 xlo xhi").replace("# fiber 7", "# fibre 7"))
    net = read_data(path)
    assert net.dim == 2 and net.fibers.tolist() == [-1]  # not a fiber comment


def test_not_a_text_file(tmp_path):
    path = tmp_path / "n.data"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(DataFileError, match=f"^{path}: not a text file$"):
        read_data(path)


def test_nodes_follow_atom_ids_and_bonds_follow_bond_ids(tmp_path):
    text = HEADER.format(dim=2, x="0.0 4.0 xlo xhi").replace("2 atoms", "3 atoms").replace(
        "1 bonds", "2 bonds")
    text = text.replace("1 1 1 0.5 1.0 0.0\n2 1 1 1.5 1.0 0.0\n",
                        "9 1 1 2.5 1.0 0.0\n2 1 1 1.5 1.0 0.0\n5 1 1 0.5 1.0 0.0\n")
    text = text.replace("1 1 1 2 # fiber 7\n", "8 1 9 2 # fiber 1\n3 1 5 2 # fiber 2\n")
    path = tmp_path / "n.data"
    path.write_text(text)
    net = read_data(path)
    # atoms 2, 5, 9 -> nodes 0, 1, 2; bonds 3 (5-2), 8 (9-2)
    np.testing.assert_array_equal(net.positions, [[1.5, 1.0], [0.5, 1.0], [2.5, 1.0]])
    np.testing.assert_array_equal(net.bonds, [[1, 0], [2, 0]])
    np.testing.assert_array_equal(net.fibers, [2, 1])


def bent_fibers() -> Network:
    """Two straight fibers with rest lengths 1 and 2 (l_ijk = 1, 1.5, 2) and a free bond."""
    pos = [[1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [5.0, 1.0], [7.0, 1.0], [1.0, 3.0]]
    bonds = [[0, 1], [1, 2], [2, 3], [3, 4], [0, 5]]
    return Network(pos, Box((12.0, 12.0)), bonds, [1.0, 1.0, 2.0, 2.0, 2.0], [0, 0, 0, 0, -1])


def section(text: str, name: str) -> list[str]:
    return text.split(f"\n{name}\n\n")[1].split("\n\n")[0].splitlines()


def test_bending_sections_group_triplets_by_rest_length(tmp_path):
    net, kappa = bent_fibers(), 0.3
    path = tmp_path / "b.data"
    write_data(net, path, kappa=kappa)
    text = path.read_text()
    n = TERMS_PER_ANGLE
    assert f"{3 * n} angles" in text and f"{3 * n} angle types" in text
    assert "Atoms # angle" in text
    coeffs = section(text, "Angle Coeffs # hybrid")
    # one group per distinct l_ijk, in increasing order: 1.0, 1.5, 2.0
    for g, l_ijk in enumerate((1.0, 1.5, 2.0)):
        expected = lammps_angle_coeffs(kappa / l_ijk)
        assert coeffs[g * n:(g + 1) * n] == [f"{g * n + t + 1} {c}"
                                             for t, c in enumerate(expected)]
    angles = [line.split() for line in section(text, "Angles")]
    assert len(angles) == 3 * n
    triplets = {tuple(map(int, a[2:])) for a in angles}
    assert triplets == {(1, 2, 3), (2, 3, 4), (3, 4, 5)}
    for a in angles:  # each triplet's terms use its own group's types
        l_ijk = {(1, 2, 3): 1.0, (2, 3, 4): 1.5, (3, 4, 5): 2.0}[tuple(map(int, a[2:]))]
        group = (1.0, 1.5, 2.0).index(l_ijk)
        assert group * n < int(a[1]) <= (group + 1) * n
    assert sorted(int(a[0]) for a in angles) == list(range(1, 3 * n + 1))
    assert read_data(path) == net


def test_write_checks_kappa_and_mu(tmp_path):
    with pytest.raises(ParameterError, match=r"^kappa: must be in \[0, inf\), got -0.1"):
        write_data(bent_fibers(), tmp_path / "x.data", kappa=-0.1)
    with pytest.raises(ParameterError, match=r"^mu: must be in \(0, inf\), got -1.0"):
        write_data(bent_fibers(), tmp_path / "x.data", mu=-1.0)
    with pytest.raises(ParameterError, match="^title: must be a single line"):
        write_data(bent_fibers(), tmp_path / "x.data", title="a\rb")
    assert not (tmp_path / "x.data").exists()
    write_data(bent_fibers(), tmp_path / "t.data", title="my network")
    assert (tmp_path / "t.data").read_text().splitlines()[0] == "my network"


def test_exponent_notation_and_absent_counts(tmp_path):
    """Numbers such as 4e0 (LAMMPS writes them) are numbers, not section names; a file
    with neither a bond count nor a Bonds section has no bonds."""
    text = HEADER.format(dim=2, x="0e0 4e0 xlo xhi").replace("1 1 1 0.5 1.0", "1 1 1 5e-1 1e0")
    path = tmp_path / "n.data"
    path.write_text(text)
    net = read_data(path)
    assert net.box.lengths == (4.0, 4.0) and net.positions[0].tolist() == [0.5, 1.0]
    bare = text.split("Bonds")[0].replace("1 bonds\n", "").replace("1 bond types\n", "")
    path.write_text(bare.replace("Bond Coeffs\n\n1 0.5 1.0\n", ""))
    assert read_data(path).n_bonds == 0


@pytest.mark.parametrize("tilts, shown", [("0.5 -0.25 0.0", "xz = -0.25, yz = 0.0"),
                                          ("0.5 0.0 0.125", "xz = 0.0, yz = 0.125"),
                                          ("0.0 -0.25 0.125", "xz = -0.25, yz = 0.125")])
def test_a_planar_file_with_an_out_of_plane_tilt_is_not_2d(tilts, shown, tmp_path):
    path = tmp_path / "n.data"
    text = HEADER.format(dim=2, x="0.0 4.0 xlo xhi")
    text = text.replace("-0.5 0.5 zlo zhi\n", f"-0.5 0.5 zlo zhi\n{tilts} xy xz yz\n")
    path.write_text(text)
    with pytest.raises(DataFileError, match=f"^{path}: a 2D box needs xz = yz = 0, got {shown}$"):
        read_data(path)


def test_ids_count_from_1_and_dim_errors(tmp_path):
    net = bent_fibers()
    path = tmp_path / "n.data"
    write_data(net, path)
    text = path.read_text()
    assert [int(line.split()[0]) for line in section(text, "Atoms # bond")] == \
        list(range(1, net.n_nodes + 1))
    assert [int(line.split()[0]) for line in section(text, "Bonds")] == \
        list(range(1, net.n_bonds + 1))
    with pytest.raises(ParameterError, match=r"^dim: must be 2, 3 or None, got 1$"):
        read_data(path, dim=1)
    lifted = Network(np.column_stack([net.positions, np.arange(net.n_nodes) * 0.1]),
                     Box((12.0, 12.0, 12.0)), net.bonds, net.rest_lengths, net.fibers)
    write_data(lifted, path)
    with pytest.raises(DataFileError, match=f"^{path}: atoms have different z, so the "
                                            "network cannot be 2D$"):
        read_data(path, dim=2)


def test_mu_is_1_unless_given(tmp_path):
    """write_data without mu: K = 1 / (2 l0) for every bond type (r0 = l0)."""
    net = bent_fibers()
    path = tmp_path / "n.data"
    write_data(net, path)
    assert section(path.read_text(), "Bond Coeffs # harmonic") == \
        [f"{t} {0.5 / r!r} {r!r}" for t, r in enumerate(sorted(set(net.rest_lengths.tolist())), 1)]


def test_without_a_recorded_dimension_the_z_coordinates_decide(tmp_path):
    """A file without the '# lmpfiber dimension' line (written by LAMMPS or by hand): 3D when
    its atoms have different z, 2D when they share one."""
    path = tmp_path / "n.data"
    text = HEADER.format(dim=3, x="0.0 4.0 xlo xhi").replace("# lmpfiber dimension 3\n", "")
    path.write_text(text.replace(" 1.5 1.0 0.0\n", " 1.5 1.0 0.25\n"))
    net = read_data(path)
    assert net.dim == 3 and net.box.lengths == (4.0, 4.0, 1.0)
    assert net.positions.tolist() == [[0.5, 1.0, 0.0], [1.5, 1.0, 0.25]]
    path.write_text(text)
    assert read_data(path).dim == 2
