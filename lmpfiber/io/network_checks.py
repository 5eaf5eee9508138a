"""Geometry checks of a network read from a file, each error naming the file and the line.

A data file may parse and still not describe a periodic spring network: atoms more than one
box period outside the box (not the periodic cell of the network: a file of another system,
or a box that was cut or shrink-wrapped), a bond listed twice (the same atoms, rest length
and fiber: parallel bonds of two fibers are allowed), or a bond joining two atoms at the same
place (its direction, and so its force, is undefined). Atoms outside the box by
less than a period are periodic images, as LAMMPS's ``read_data`` takes them (it wraps them).
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import DataFileError
from ..physics.network import Box

#: How far outside the box an atom may lie, in box periods (fractional coordinates in
#: [-OUTSIDE, 1 + OUTSIDE)).
OUTSIDE = 1.0


def check_network_file(path: str | os.PathLike, positions: np.ndarray, box: Box,
                       bonds: np.ndarray, rest: np.ndarray, fibers: np.ndarray,
                       atom_lines: np.ndarray, bond_lines: np.ndarray) -> None:
    """Refuse atoms outside ``box``, duplicate bonds and zero-length bonds of the file
    ``path`` (``rest``, ``fibers``: each bond's rest length and fiber; ``*_lines``: the line
    of each node and bond)."""
    frac = np.linalg.solve(box.matrix, (positions - np.asarray(box.origin)).T).T
    outside = ((frac < -OUTSIDE) | (frac >= 1 + OUTSIDE)).any(axis=1)
    if outside.any():
        k = int(np.argmax(outside))
        raise DataFileError(f"atom at {tuple(positions[k].tolist())} lies more than a box "
                            f"period outside the periodic box (origin {box.origin}, edges "
                            f"{box.lengths}, tilts {box.tilts}); {int(outside.sum())} atoms do: "
                            "the box is not the network's periodic cell", path=path,
                            line=int(atom_lines[k]))
    if not len(bonds):
        return
    keys = np.column_stack([np.sort(bonds, axis=1).astype(float), rest, fibers])
    order = np.lexsort(keys.T[::-1])
    same = (keys[order][1:] == keys[order][:-1]).all(axis=1)
    if same.any():
        first, second = sorted(int(bond_lines[order[k]]) for k in
                               (int(np.argmax(same)), int(np.argmax(same)) + 1))
        raise DataFileError(f"the bond of line {first} is listed again (the same two atoms, "
                            "rest length and fiber)", path=path, line=second)
    vectors = box.minimum_image(positions[bonds[:, 1]] - positions[bonds[:, 0]])
    zero = ~(np.abs(vectors) > 0).any(axis=1)
    if zero.any():
        b = int(np.argmax(zero))
        raise DataFileError("bond of zero length: its two atoms sit at the same place, so its "
                            "direction and force are undefined", path=path,
                            line=int(bond_lines[b]))


def file_dimension(path: str | os.PathLike, requested: int | None, recorded: int | None,
                   planar: bool) -> int:
    """The dimension to read the file ``path`` in: ``requested``, else the ``recorded`` one
    (``# lmpfiber dimension``), else 2 if ``planar`` (all atoms at one z), else 3. A 2D file
    read as 3D (it would have no stiffness out of its plane) and a non-planar one read as 2D
    are refused."""
    if requested == 3 and recorded == 2:
        raise DataFileError("records a 2D network (all atoms at z = 0): in 3D it has no "
                            "stiffness out of its plane, so dim 3 is refused; read it as 2D",
                            path=path)
    dim = requested or recorded or (2 if planar else 3)
    if dim == 2 and not planar:
        raise DataFileError("atoms have different z, so the network cannot be 2D", path=path)
    return dim
