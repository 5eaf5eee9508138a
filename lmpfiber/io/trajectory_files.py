"""The files of a trajectory of relaxed states, as LAMMPS writes them (``templates/frame.lmp``).

A trajectory named ``traj`` (or ``traj.lammpstrj``) is four files side by side:

    traj.lammpstrj        dump custom: ``id type x y z ix iy iz fx fy fz`` per atom, sorted by id;
                          x as LAMMPS holds it (in or just outside the cell) with its image flags
    traj.bonds.lammpstrj  dump local (label BONDS, as OVITO reads bonds): per bond ``atom1 atom2
                          type length force``, the force LAMMPS's bond force -dE/dr, negative
                          in tension
    traj.frames.txt       one line per frame: frame step gamma energy sigma_xx .. sigma_yz fnorm
                          fmax xlo ylo zlo lx ly lz xy xz yz (sigma = -p, virial only; the exact
                          box; gamma unwrapped: box flips do not change it)
    traj.data             the network's data file at gamma = 0 (the Python driver writes it; a
                          standalone ``lmp -in templates/shear.lmp`` run reads its own ``data``)

Every float is written with 17 significant digits, so the files hold the states exactly.
:func:`read_bond_frames` and :func:`read_frames` read the bond dump and the frames table; the
atom dump is read by MDAnalysis (:func:`lmpfiber.load_trajectory`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DataFileError
from ..physics.network import Box

#: Suffix of the atom dump; the other files are named from the stem before it.
DUMP_SUFFIX = ".lammpstrj"
#: Columns of the frames table, in order.
FRAME_COLUMNS = ("frame", "step", "gamma", "energy", "sigma_xx", "sigma_yy", "sigma_zz",
                 "sigma_xy", "sigma_xz", "sigma_yz", "fnorm", "fmax", "xlo", "ylo", "zlo",
                 "lx", "ly", "lz", "xy", "xz", "yz")
#: Columns of the bond dump, in order, as named in the file.
BOND_COLUMNS = ("atom1", "atom2", "type", "length", "force")
_BOND_HEADER = ("ITEM: TIMESTEP", None, "ITEM: NUMBER OF BONDS", None, "ITEM: BOX BOUNDS")


@dataclass(frozen=True)
class TrajectoryFiles:
    """Paths of one trajectory's files (see the module docstring)."""

    atoms: Path
    bonds: Path
    frames: Path
    data: Path

    @classmethod
    def of(cls, path: str | os.PathLike) -> "TrajectoryFiles":
        """The files of the trajectory ``path``: ``traj.lammpstrj`` or its stem ``traj``."""
        text = os.fspath(path)
        stem = text[: -len(DUMP_SUFFIX)] if text.endswith(DUMP_SUFFIX) else text
        if not Path(stem).name:
            raise DataFileError(f"a trajectory needs a file name, got {text!r}")
        return cls(Path(stem + DUMP_SUFFIX), Path(stem + ".bonds" + DUMP_SUFFIX),
                   Path(stem + ".frames.txt"), Path(stem + ".data"))

    def missing(self) -> list[Path]:
        """The dump files (atoms, bonds, frames) that do not exist."""
        return [p for p in (self.atoms, self.bonds, self.frames) if not p.is_file()]


@dataclass(frozen=True)
class BondFrames:
    """The bond dump: ``steps`` (F,) LAMMPS time steps and ``values`` (F, Nb, 5) in the
    order of :data:`BOND_COLUMNS` (atom ids 1-based, bond type, length in length units,
    force -dE/dr)."""

    steps: np.ndarray
    values: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """One column over all frames, shape (F, Nb)."""
        return self.values[:, :, BOND_COLUMNS.index(name)]


def read_bond_frames(path: str | os.PathLike) -> BondFrames:
    """Read a bond dump (``dump local`` of ``templates/frame.lmp``); :class:`DataFileError`
    if a frame is malformed or the frames differ in their number of bonds."""
    lines = Path(path).read_text().splitlines()
    if len(lines) < 9:
        raise DataFileError(f"{path}: not a bond dump (fewer than 9 lines)")
    try:
        n = int(lines[3])
    except ValueError:
        raise DataFileError(f"{path}: line 4 should be the number of bonds, "
                            f"got {lines[3]!r}") from None
    per = 9 + n
    if len(lines) % per:
        raise DataFileError(f"{path}: {len(lines)} lines is not a whole number of frames of "
                            f"{n} bonds ({per} lines each)")
    frames = len(lines) // per
    for k in range(frames):
        head = lines[k * per: k * per + 9]
        wrong = [i for i, want in enumerate(_BOND_HEADER)
                 if want is not None and not head[i].startswith(want)]
        if wrong or head[3].strip() != str(n) or tuple(head[8].split()[2:]) != BOND_COLUMNS:
            raise DataFileError(f"{path}: frame {k} (line {k * per + 1}) is not a frame of "
                                f"{n} bonds with columns {' '.join(BOND_COLUMNS)}")
    steps = np.array([int(lines[k * per + 1]) for k in range(frames)], dtype=np.int64)
    body = [line for k in range(frames) for line in lines[k * per + 9:(k + 1) * per]]
    values = np.loadtxt(body, dtype=float, ndmin=2).reshape(frames, n, len(BOND_COLUMNS))
    return BondFrames(steps, values)


def read_frames(path: str | os.PathLike) -> pd.DataFrame:
    """Read a frames table (columns :data:`FRAME_COLUMNS`; ``frame`` and ``step`` integers)."""
    path = Path(path)
    with open(path, encoding="utf-8") as f:
        header = f.readline().lstrip("#").split()
    if tuple(header) != FRAME_COLUMNS:
        raise DataFileError(f"{path}: not a frames table (its header should be "
                            f"'# {' '.join(FRAME_COLUMNS)}')")
    values = np.loadtxt(path, dtype=float, comments="#", ndmin=2)  # exact decimal -> double
    if values.shape[1] != len(FRAME_COLUMNS):
        raise DataFileError(f"{path}: rows of {values.shape[1]} columns, the header names "
                            f"{len(FRAME_COLUMNS)}")
    table = pd.DataFrame(values, columns=list(FRAME_COLUMNS))
    for name in ("frame", "step"):
        table[name] = table[name].astype(np.int64)
    if not np.array_equal(table["frame"], np.arange(len(table))):
        raise DataFileError(f"{path}: frames are not numbered 0, 1, ... in order")
    return table


def frame_box(row: pd.Series | dict, dim: int) -> Box:
    """The periodic box of one frames-table row (2D: lx, ly, xy and the lower corner)."""
    if dim == 2:
        return Box((row["lx"], row["ly"]), (row["xy"], 0.0, 0.0), (row["xlo"], row["ylo"]))
    return Box((row["lx"], row["ly"], row["lz"]), (row["xy"], row["xz"], row["yz"]),
               (row["xlo"], row["ylo"], row["zlo"]))
