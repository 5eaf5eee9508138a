"""LAMMPS data file writer and reader: round trips, foreign files, errors, MDAnalysis, LAMMPS."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from lmpfiber import Box, DataFileError, Network, ParameterError
from lmpfiber.io import read_data, write_data
from lmpfiber.physics.conventions import MU, harmonic_k


# -- fixtures ---------------------------------------------------------------------------------
def _chains(positions: np.ndarray, box: Box, chains: list[list[int]],
            rest: list[float], fibers: list[int]) -> Network:
    """Network whose bonds follow node chains; chain c gets fiber ``fibers[c]``."""
    bonds, fib = [], []
    for chain, f in zip(chains, fibers):
        bonds += list(zip(chain[:-1], chain[1:]))
        fib += [f] * (len(chain) - 1)
    rest_lengths = np.resize(np.asarray(rest, dtype=float), len(bonds))
    return Network(positions, box, bonds, rest_lengths, fib)


def net2d() -> Network:
    """2D, tilted, origin off zero (xlo + Lx is inexact), mixed rest lengths and fibers."""
    rng = np.random.default_rng(7)
    grid = np.array([(i, j) for j in range(4) for i in range(5)], dtype=float) * 1.5
    pos = grid + rng.uniform(-0.2, 0.2, grid.shape) + (0.7, -0.3)
    pos[3, 0] = -0.4  # outside the primary cell: kept as written
    box = Box((7.5, 6.0), (0.7, 0.0, 0.0), (0.7, -0.3))
    rows = [[5 * j + i for i in range(5)] for j in range(4)]
    cols = [[5 * j + i for j in range(4)] for i in range(5)]
    return _chains(pos, box, rows + cols, [1.5, 1 / 3, 0.1, np.pi / 3, 1.5],
                   [0, 1, 2, 12, -1, -1, 40, -1, 41])


def net3d() -> Network:
    """3D, all three tilts, inexact box bounds, mixed rest lengths and fibers."""
    rng = np.random.default_rng(11)
    grid = np.array([(i, j, k) for k in range(3) for j in range(3) for i in range(3)], float)
    pos = grid * 2.0 + rng.uniform(-0.3, 0.3, grid.shape) + (0.1, 0.2, 0.3)
    box = Box((6.0, 6.1, 6.2), (0.3, -0.2, 0.1), (0.1, 0.2, 0.7))
    chains = [[9 * k + 3 * j + i for i in range(3)] for k in range(3) for j in range(3)]
    chains += [[9 * k + 3 * j + i for k in range(3)] for j in range(3) for i in range(3)]
    return _chains(pos, box, chains, [2.0, 1 / 7, 2.0, 0.3], list(range(9)) + [-1] * 9)


def planar3d() -> Network:
    """3D network whose nodes all share one z: the recorded dimension keeps it 3D."""
    pos = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    return Network(pos, Box((4.0, 4.0, 4.0)), [(0, 1), (1, 2)], [1.0, 1.0], [3, 3])


NETWORKS = {"2d": net2d, "3d": net3d, "planar3d": planar3d}


@pytest.fixture(params=sorted(NETWORKS))
def net(request) -> Network:
    return NETWORKS[request.param]()


def test_fixtures_exercise_inexact_box_bounds():
    box = net2d().box
    assert (box.origin[0] + box.lengths[0]) - box.origin[0] != box.lengths[0]


# -- round trip -------------------------------------------------------------------------------
def test_round_trip_is_lossless_and_byte_identical(net, tmp_path):
    first, second = tmp_path / "a.data", tmp_path / "b.data"
    write_data(net, first, mu=2.5)
    back = read_data(first)
    assert back == net
    write_data(back, second, mu=2.5)
    assert first.read_bytes() == second.read_bytes()


def test_written_layout(tmp_path):
    net = net2d()
    path = tmp_path / "n.data"
    write_data(net, path, mu=2.0)
    text = path.read_text()
    lines = text.splitlines()
    assert lines[0] == "LAMMPS data file written by lmpfiber"
    assert lines[1] == "# lmpfiber dimension 2"
    assert f"{net.n_nodes} atoms" in lines and f"{net.n_bonds} bonds" in lines
    assert "1 atom types" in lines and "4 bond types" in lines
    assert "-0.5 0.5 zlo zhi" in lines and "0.7 0.0 0.0 xy xz yz" in lines
    assert "0.7 8.2 xlo xhi # length 7.5" in lines
    # bond types in increasing rest length, K = mu / (2 l0), r0 = l0
    coeffs = text.split("Bond Coeffs # harmonic\n\n")[1].split("\n\n")[0].splitlines()
    l0 = sorted(set(net.rest_lengths))
    assert coeffs == [f"{t} {float(harmonic_k(r, 2.0))!r} {float(r)!r}"
                      for t, r in enumerate(l0, 1)]
    atoms = text.split("Atoms # bond\n\n")[1].split("\n\n")[0].splitlines()
    assert all(line.startswith(f"{i} 1 1 ") and line.endswith(" 0.0")
               for i, line in enumerate(atoms, 1))
    bonds = text.split("Bonds\n\n")[1].splitlines()
    for line, (i, j), r, f in zip(bonds, net.bonds, net.rest_lengths, net.fibers):
        _, t, a, b, *comment = line.split(maxsplit=4)
        assert (int(a), int(b), l0[int(t) - 1]) == (i + 1, j + 1, r)
        assert comment == ([] if f == -1 else [f"# fiber {f}"])


@pytest.mark.parametrize("dim", [2, 3])
def test_round_trip_without_bonds(dim, tmp_path):
    for positions in (np.zeros((0, dim)), np.eye(2, dim)):
        net = Network(positions, Box((2.0,) * dim), np.zeros((0, 2), int), [])
        write_data(net, tmp_path / "e.data")
        assert read_data(tmp_path / "e.data") == net


def test_no_tilt_line_without_tilt(tmp_path):
    net = Network([[0.0, 0.0], [1.0, 0.0]], Box((3.0, 3.0)), [(0, 1)], [1.0])
    write_data(net, tmp_path / "o.data")
    assert "xy xz yz" not in (tmp_path / "o.data").read_text()
    assert read_data(tmp_path / "o.data") == net


def test_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "n.data"
    path.write_text("old\n")

    def crash(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(KeyboardInterrupt):
        write_data(net2d(), path)
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["n.data"]


def test_write_rejects_bad_parameters(tmp_path):
    with pytest.raises(ParameterError, match="mu"):
        write_data(net2d(), tmp_path / "x.data", mu=0.0)
    with pytest.raises(ParameterError, match="title"):
        write_data(net2d(), tmp_path / "x.data", title="two\nlines")


def test_explicit_dim(tmp_path):
    path = tmp_path / "p.data"
    write_data(planar3d(), path)
    flat = read_data(path, dim=2)
    assert flat.dim == 2 and np.array_equal(flat.positions, planar3d().positions[:, :2])
    write_data(net3d(), path)
    with pytest.raises(DataFileError, match="different z"):
        read_data(path, dim=2)
    with pytest.raises(ParameterError, match="dim"):
        read_data(path, dim=1)


# -- foreign files ----------------------------------------------------------------------------
FOREIGN = """\
Hand-written network: comments, images, shuffled ids, one bond type per bond

  4 atoms   # four nodes
  3 bonds
  2 angles
  2 atom types
  3 bond types
  1 angle types
 -1.0 3.0 xlo xhi
 -2.0 2.0 ylo yhi
  0.0 4.0 zlo zhi
  0.5 -0.25 0.125 xy xz yz

Bonds   # shuffled bond ids, before Atoms

3 2 30 7   # no fiber comment: fiber -1
1 1 7 12 # fiber 5
2 3 12 3

Velocities

7 0.0 0.0 0.0
12 0.0 0.0 0.0
3 0.0 0.0 0.0
30 0.0 0.0 0.0

Atoms # bond

30 1 2 1.5 0.5 2.0 0 0 0
7 1 1 0.0 0.0 1.0 1 -1 0   # image flags are ignored
12 2 1 1.0 0.0 1.0 0 0 0
# a comment inside a section
3 2 2 1.0 1.0 1.5 0 0 -1

Masses

1 1.0
2 2.0

Angles

1 1 7 12 3
2 1 30 7 12

Angle Coeffs

1 1.0 180.0

Bond Coeffs

1 0.5 1.0
2 0.25 1.118033988749895
3 1.0 0.5
"""


def test_reads_foreign_file(tmp_path):
    path = tmp_path / "foreign.data"
    path.write_text(FOREIGN)
    net = read_data(path)
    # atom ids 3, 7, 12, 30 -> nodes 0, 1, 2, 3; bonds in increasing bond id
    expected = Network(
        [[1.0, 1.0, 1.5], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.5, 0.5, 2.0]],
        Box((4.0, 4.0, 4.0), (0.5, -0.25, 0.125), (-1.0, -2.0, 0.0)),
        [(1, 2), (2, 0), (3, 1)], [1.0, 0.5, 1.118033988749895], [5, -1, -1])
    assert net == expected


def test_reads_planar_foreign_file_as_2d(tmp_path):
    text = FOREIGN.replace(" 2.0 0 0 0", " 1.0 0 0 0").replace(" 1.5 0 0 -1", " 1.0 0 0 -1")
    path = tmp_path / "flat.data"
    path.write_text(text.replace("0.5 -0.25 0.125 xy xz yz", "0.5 0.0 0.0 xy xz yz"))
    net = read_data(path)
    assert net.dim == 2 and net.box == Box((4.0, 4.0), (0.5, 0.0, 0.0), (-1.0, -2.0))
    assert np.array_equal(net.positions[:, 0], [1.0, 0.0, 1.0, 1.5])
    path.write_text(text)  # xz, yz tilts cannot be 2D
    with pytest.raises(DataFileError, match="xz = yz = 0"):
        read_data(path)


# -- malformed files --------------------------------------------------------------------------
def _edit(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


MALFORMED = {
    "truncated Atoms": (lambda t: _edit(t, "3 2 2 1.0 1.0 1.5 0 0 -1\n", ""),
                        r":\d+: Atoms section has 3 lines but the header declares 4 atoms"),
    "bond to missing atom": (lambda t: _edit(t, "2 3 12 3", "2 3 12 4"),
                             r":\d+: bond 2 references missing atom 4"),
    "missing Bond Coeffs": (lambda t: t.split("Bond Coeffs")[0],
                            r": no Bond Coeffs section"),
    "bond type without coeffs": (lambda t: _edit(_edit(t, "3 1.0 0.5\n", ""), "3 bond types",
                                                 "2 bond types"),
                                 r":\d+: bond type 3 has no Bond Coeffs"),
    "garbage number": (lambda t: _edit(t, "12 2 1 1.0 0.0", "12 2 1 1.O 0.0"),
                       r":\d+: x: '1.O' is not a number"),
    "garbage count": (lambda t: _edit(t, "3 bonds", "3.5 bonds"),
                      r":\d+: bonds: '3.5' is not an integer"),
    "short Atoms line": (lambda t: _edit(t, "12 2 1 1.0 0.0 1.0 0 0 0", "12 2 1 1.0 0.0"),
                         r":\d+: Atoms line needs 6 or 9 columns"),
    "unknown section": (lambda t: _edit(t, "Masses", "Ellipsoids"),
                        r":\d+: unknown or unsupported section 'Ellipsoids'"),
    "bonds count mismatch": (lambda t: _edit(t, "3 bonds", "4 bonds"),
                             r":\d+: Bonds section has 3 lines but the header declares 4"),
    "no Atoms": (lambda t: re.sub(r"Atoms # bond\n.*?\n\n(?=Masses)", "", t, flags=re.S),
                 r": no Atoms section"),
    "unsupported bond style": (lambda t: _edit(t, "Bond Coeffs\n", "Bond Coeffs # fene\n"),
                               r":\d+: bond style 'fene' is not supported \(need harmonic: "
                               r"type K r0\)$"),
    "duplicate atom id": (lambda t: _edit(t, "3 2 2 1.0 1.0 1.5", "7 2 2 1.0 1.0 1.5"),
                          r":\d+: atom id 7 already defined on line \d+"),
    "garbage header": (lambda t: _edit(t, "  3 bonds\n", "  3 bonds\nhello 3\n"),
                       r":\d+: unknown or unsupported section 'hello 3'"),
    "unknown header": (lambda t: _edit(t, "  3 bonds\n", "  3 bonds\n3 widgets\n"),
                       r":\d+: unrecognised header line '3 widgets'"),
    "bad tilt count": (lambda t: _edit(t, "0.5 -0.25 0.125 xy", "0.5 -0.25 xy"),
                       r":\d+: unrecognised header line"),
    "empty box": (lambda t: _edit(t, "-2.0 2.0 ylo", "2.0 2.0 ylo"),
                  r":\d+: ylo yhi: upper bound 2.0 must exceed lower bound 2.0"),
    "rest length too long": (lambda t: _edit(t, "3 1.0 0.5", "3 1.0 2.5"),
                             r": not a valid network: rest_lengths: bond \d+ \(l0 = 2.5\) spans"),
    "bad recorded dimension": (lambda t: _edit(t, "\n\n  4 atoms",
                                               "\n# lmpfiber dimension 4\n  4 atoms"),
                               r":2: recorded dimension '4' is not 2 or 3"),
    "second section": (lambda t: t + "\nMasses\n\n1 1.0\n",
                       r":\d+: second Masses section"),
    "count given twice": (lambda t: _edit(t, "  3 bonds\n", "  3 bonds\n3 bonds\n"),
                          r":\d+: header keyword 'bonds' given twice"),
    "box given twice": (lambda t: _edit(t, " -2.0 2.0 ylo yhi\n",
                                        " -2.0 2.0 ylo yhi\n-2 2 ylo yhi\n"),
                        r":\d+: header keyword 'ylo yhi' given twice"),
    "tilts given twice": (lambda t: _edit(t, "  0.5 -0.25 0.125 xy xz yz\n",
                                          "  0.5 -0.25 0.125 xy xz yz\n0 0 0 xy xz yz\n"),
                          r":\d+: header keyword 'xy xz yz' given twice"),
    "negative count": (lambda t: _edit(t, "  2 angles", "  -2 angles"),
                       r":\d+: angles: count -2 is negative"),
    "infinite coordinate": (lambda t: _edit(t, "12 2 1 1.0 0.0", "12 2 1 inf 0.0"),
                            r":\d+: x: 'inf' is not finite"),
    "overflowing box bound": (lambda t: _edit(t, " 0.0 4.0 zlo", " 0.0 1e999 zlo"),
                              r":\d+: zlo zhi: '1e999' is not finite"),
    "no Bonds section": (lambda t: re.sub(r"Bonds   #.*?\n\n(?=Velocities)", "", t, flags=re.S),
                         r": header declares 3 bonds but there is no Bonds section"),
    "unsupported atom style": (lambda t: _edit(t, "Atoms # bond", "Atoms # full"),
                               (r":\d+: atom style 'full' is not supported \(need bond, angle "
                                r"or molecular: id mol type x y z\)")),
    "atom id 0": (lambda t: _edit(t, "30 1 2 1.5 0.5 2.0", "0 1 2 1.5 0.5 2.0"),
                  r":\d+: atom id 0 must be >= 1"),
    "bad molecule id": (lambda t: _edit(t, "30 1 2 1.5", "30 a 2 1.5"),
                        r":\d+: molecule id: 'a' is not an integer"),
    "bad atom type": (lambda t: _edit(t, "30 1 2 1.5", "30 1 2.0 1.5"),
                      r":\d+: atom type: '2.0' is not an integer"),
    "bad image flag": (lambda t: _edit(t, "1 -1 0   #", "1.5 -1 0   #"),
                       r":\d+: image flag: '1.5' is not an integer"),
    "bad last image flag": (lambda t: _edit(t, "1 -1 0   #", "1 -1 z   #"),
                            r":\d+: image flag: 'z' is not an integer"),
    "bad atom id": (lambda t: _edit(t, "30 1 2 1.5", "30.5 1 2 1.5"),
                    r":\d+: atom id: '30.5' is not an integer"),
    "bad bond type in Bond Coeffs": (lambda t: _edit(t, "3 1.0 0.5", "2.5 1.0 0.5"),
                                     r":\d+: bond type: '2.5' is not an integer"),
    "bad r0": (lambda t: _edit(t, "3 1.0 0.5", "3 1.0 short"),
               r":\d+: r0: 'short' is not a number"),
    "bad bond type in Bonds": (lambda t: _edit(t, "2 3 12 3", "2 3.0 12 3"),
                               r":\d+: bond type: '3.0' is not an integer"),
    "bad first atom of a bond": (lambda t: _edit(t, "2 3 12 3", "2 3 12.0 3"),
                                 r":\d+: atom id: '12.0' is not an integer"),
    "bad second atom of a bond": (lambda t: _edit(t, "2 3 12 3", "2 3 12 3.0"),
                                  r":\d+: atom id: '3.0' is not an integer"),
    "Bonds without a count": (lambda t: _edit(t, "  3 bonds\n", ""),
                              r":\d+: Bonds section has 3 lines but the header declares 0 bonds$"),
    "short Bond Coeffs line": (lambda t: _edit(t, "2 0.25 1.118033988749895",
                                               "2 1.118033988749895"),
                               r":\d+: Bond Coeffs line needs 3 columns \(type K r0\), got 2"),
    "bond type out of range": (lambda t: _edit(t, "3 1.0 0.5", "4 1.0 0.5"),
                               r":\d+: bond type 4 outside 1..3"),
    "bond type 0": (lambda t: _edit(t, "1 0.5 1.0\n", "0 0.5 1.0\n"),
                    r":\d+: bond type 0 outside 1..3"),
    "Bond Coeffs twice": (lambda t: _edit(t, "3 1.0 0.5", "2 1.0 0.5"),
                          r":\d+: Bond Coeffs for bond type 2 given twice"),
    "bad K": (lambda t: _edit(t, "3 1.0 0.5", "3 stiff 0.5"), r":\d+: K: 'stiff' is not a number"),
    "zero r0": (lambda t: _edit(t, "3 1.0 0.5", "3 1.0 0.0"),
                r":\d+: r0 of bond type 3 must be > 0, got 0.0"),
    "short Bonds line": (lambda t: _edit(t, "2 3 12 3", "2 3 12"),
                         r":\d+: Bonds line needs 4 columns \(id type atom1 atom2\), got 3"),
    "duplicate bond id": (lambda t: _edit(t, "2 3 12 3", "3 3 12 3"),
                          r":\d+: bond id 3 already defined on line \d+"),
    "bad bond id": (lambda t: _edit(t, "2 3 12 3", "2.0 3 12 3"),
                    r":\d+: bond id: '2.0' is not an integer"),
    "missing box line": (lambda t: _edit(t, " -2.0 2.0 ylo yhi\n", ""),
                         r": missing 'ylo yhi' header line"),
    "numbers only header": (lambda t: _edit(t, "  3 bonds\n", "  3 bonds\n3 4\n"),
                            r":\d+: unrecognised header line '3 4'$"),
    "bad box bound": (lambda t: _edit(t, " -2.0 2.0 ylo yhi", " -2.0 2.x ylo yhi"),
                      r":\d+: ylo yhi: '2.x' is not a number$"),
    "bad length comment": (lambda t: _edit(t, " -1.0 3.0 xlo xhi",
                                           " -1.0 3.0 xlo xhi # length 4x"),
                           r":\d+: xlo xhi length: '4x' is not a number$"),
    "bad tilt": (lambda t: _edit(t, "0.5 -0.25 0.125 xy", "0.5 -0.25 0.1z xy"),
                 r":\d+: xy xz yz: '0.1z' is not a number$"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_files_raise(case, tmp_path):
    edit, message = MALFORMED[case]
    path = tmp_path / "bad.data"
    path.write_text(edit(FOREIGN))
    with pytest.raises(DataFileError, match=re.escape(str(path)) + message) as info:
        read_data(path)
    assert "\n" not in str(info.value)


def test_missing_file_raises(tmp_path):
    path = tmp_path / "nope.data"
    with pytest.raises(DataFileError, match=re.escape(f"{path}: cannot read: No such file")):
        read_data(path)


# -- MDAnalysis -------------------------------------------------------------------------------
@pytest.mark.parametrize("atom_style", [None, "id resid type x y z"])
def test_mdanalysis_reads_file(net, atom_style, tmp_path):
    mda = pytest.importorskip("MDAnalysis")
    from MDAnalysis.lib.mdamath import triclinic_box

    path = tmp_path / "n.data"
    write_data(net, path)
    kwargs = {} if atom_style is None else {"atom_style": atom_style}
    u = mda.Universe(str(path), format="DATA", **kwargs)
    assert u.atoms.n_atoms == net.n_nodes
    assert len(u.bonds) == net.n_bonds
    assert {tuple(sorted(b)) for b in u.bonds.indices} == {tuple(sorted(b)) for b in net.bonds}
    h = np.zeros((3, 3))
    h[: net.dim, : net.dim] = net.box.matrix
    if net.dim == 2:
        h[2, 2] = 1.0
    np.testing.assert_allclose(u.dimensions, triclinic_box(*h.T), rtol=1e-6)
    pos = np.zeros((net.n_nodes, 3))
    pos[:, : net.dim] = net.positions
    np.testing.assert_allclose(u.atoms.positions, pos, rtol=1e-6, atol=1e-6)


# -- LAMMPS -----------------------------------------------------------------------------------
@pytest.fixture
def lammps():
    load = pytest.importorskip("lmpfiber.engines.lammps.library")
    lmp = load.new_instance()
    yield lmp
    lmp.close()


def _load(lmp, path: Path, dim: int, cutoff: float) -> None:
    for cmd in ("units lj", f"dimension {dim}", "atom_style bond", "boundary p p p",
                "bond_style harmonic", f"read_data {path}", f"comm_modify cutoff {cutoff}",
                "compute lmpf_e all pe", "thermo_modify norm no", "run 0"):
        lmp.command(cmd)


def test_lammps_reads_file(net, lammps, tmp_path):
    path = tmp_path / "n.data"
    mu = 1.7
    write_data(net, path, mu=mu)
    _load(lammps, path, net.dim, 2.5 * net.rest_lengths.max())
    assert lammps.get_natoms() == net.n_nodes
    assert lammps.extract_global("nbonds") == net.n_bonds
    boxlo, boxhi, xy, yz, xz, periodicity, _ = lammps.extract_box()
    lo = np.array(net.box.origin + ((-0.5,) if net.dim == 2 else ()))
    lengths = np.array(net.box.lengths + ((1.0,) if net.dim == 2 else ()))
    assert np.array_equal(boxlo, lo)
    assert np.array_equal(boxhi, lo + lengths)
    assert (xy, xz, yz) == net.box.tilts
    assert list(periodicity) == [1, 1, 1]
    # harmonic K, r0 and topology reproduce paper Eq. 1: E = mu/2 sum (l - l0)^2 / l0
    l, l0 = net.bond_lengths(), net.rest_lengths
    energy = 0.5 * mu * np.sum((l - l0) ** 2 / l0)
    assert lammps.extract_compute("lmpf_e", 0, 0) == pytest.approx(energy, rel=1e-12)


def test_reads_lammps_write_data_output(net, lammps, tmp_path):
    path, out = tmp_path / "n.data", tmp_path / "lammps.data"
    write_data(net, path, mu=MU)
    _load(lammps, path, net.dim, 2.5 * net.rest_lengths.max())
    lammps.command(f"write_data {out}")
    back = read_data(out, dim=net.dim)  # LAMMPS wraps positions, writes r0 with %g
    assert back.box.origin == net.box.origin and back.box.tilts == net.box.tilts
    assert np.allclose(back.box.lengths, net.box.lengths, rtol=1e-15)  # xhi - xlo rounds

    def canonical(n: Network) -> np.ndarray:  # LAMMPS writes bonds in its own order
        rows = np.column_stack([np.sort(n.bonds, axis=1), n.rest_lengths])
        return rows[np.lexsort(rows.T[::-1])]

    a, b = canonical(back), canonical(net)
    assert np.array_equal(a[:, :2], b[:, :2])
    assert np.allclose(a[:, 2], b[:, 2], rtol=1e-5)
    assert (back.fibers == -1).all()
    moved = net.box.minimum_image(back.positions - net.positions)
    assert np.allclose(moved, 0.0, atol=1e-12)
