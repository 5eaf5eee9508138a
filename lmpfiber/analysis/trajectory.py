"""Trajectories of relaxed states in MDAnalysis (:func:`load_trajectory`).

The topology (atoms, bonds) comes from the network's LAMMPS data file, the frames from the
atom dump (MDAnalysis's ``LAMMPSDUMP`` reader); the frames table and the bond dump of
:mod:`lmpfiber.io.trajectory_files` are attached to every frame by an on-the-fly
transformation (:class:`FrameData`), as ``ts.data`` entries:

    gamma          strain of the frame (unwrapped: box flips do not change it)
    energy         total elastic energy (energy units); ``stress`` sigma = -p, Voigt
                   xx yy zz xy xz yz (energy/length^dim); ``fnorm`` the force 2-norm
    box            the exact periodic box (:class:`lmpfiber.Box`)
    positions      node positions (N, dim) in float64 exactly as LAMMPS held them (MDAnalysis
                   keeps ``ts.positions`` in float32 and shifts the cell's lower corner to 0)
    bond_tension   bond tension f = mu (l - l0) / l0 (force units, tension positive), in the
                   order of ``u.bonds``; ``bond_length`` the bond lengths (length units)

Do not pass ``unwrap_images=True`` to MDAnalysis for these files: its LAMMPS reader adds image
flags times the box lengths and ignores the tilt of a sheared box. :func:`frame_state` gives
one frame as lmpfiber objects (network order), what the pictures draw.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass

import MDAnalysis as mda
import numpy as np
import pandas as pd
from MDAnalysis.transformations.base import TransformationBase

from ..errors import DataFileError, ParameterError
from ..io import read_data
from ..io.trajectory_files import (BondFrames, TrajectoryFiles, frame_box, read_bond_frames,
                                   read_frames)
from ..physics.conventions import VOIGT
from ..physics.network import Box, Network

#: The Atoms columns of lmpfiber's data files (``atom_style bond`` and ``angle``).
ATOM_STYLE = "id resid type x y z"


def _bond_keys(pairs: np.ndarray, n_nodes: int) -> np.ndarray:
    """One integer per unordered node pair (0-based indices)."""
    pairs = np.sort(np.asarray(pairs, dtype=np.int64), axis=-1)
    return pairs[..., 0] * n_nodes + pairs[..., 1]


def _order(keys: np.ndarray, of: np.ndarray, what: str) -> np.ndarray:
    """Index into ``keys`` (unique) of every entry of ``of``; DataFileError if one is missing."""
    sorter = np.argsort(keys)
    at = np.searchsorted(keys, of, sorter=sorter)
    at = np.minimum(at, len(keys) - 1)
    found = keys[sorter[at]] == of
    if not found.all():
        raise DataFileError(f"{what}: {int((~found).sum())} bonds are not bonds of the data file")
    return sorter[at]


class FrameData(TransformationBase):
    """The on-the-fly transformation of :func:`load_trajectory`: per frame, the frames-table
    row and the bond dump's tensions and lengths as ``ts.data`` entries (module docstring).

    network  the network of the data file; ``frames`` the frames table; ``bonds`` the bond
    dump; ``universe_order`` (Nb,) the network bond of each bond of ``u.bonds``.
    """

    def __init__(self, network: Network, frames: pd.DataFrame, bonds: BondFrames,
                 universe_order: np.ndarray):
        super().__init__(max_threads=None, parallelizable=True)
        self.network = network
        self.frames = frames
        self.universe_order = universe_order
        keys = _bond_keys(network.bonds, network.n_nodes)
        atoms = bonds.values[:, :, :2].astype(np.int64) - 1  # 1-based atom ids
        in_network = np.stack([_order(keys, _bond_keys(a, network.n_nodes), "bond dump")
                               for a in atoms])
        rows = np.arange(len(atoms))[:, None]
        self.tensions = np.empty(in_network.shape)
        self.lengths = np.empty(in_network.shape)
        self.tensions[rows, in_network] = -bonds.column("force")  # LAMMPS: -dE/dr
        self.lengths[rows, in_network] = bonds.column("length")

    def _transform(self, ts):
        k = ts.frame
        row = self.frames.iloc[k]
        dim = self.network.dim
        ts.data["gamma"] = float(row["gamma"])
        ts.data["energy"] = float(row["energy"])
        ts.data["stress"] = row[[f"sigma_{c}" for c in VOIGT]].to_numpy(dtype=float)
        ts.data["fnorm"] = float(row["fnorm"])
        ts.data["box"] = frame_box(row, dim)
        ts.data["positions"] = np.column_stack([ts.data[c] for c in "xyz"[:dim]])
        ts.data["bond_tension"] = self.tensions[k, self.universe_order]
        ts.data["bond_length"] = self.lengths[k, self.universe_order]
        return ts


def load_trajectory(data: str | os.PathLike, dump: str | os.PathLike) -> mda.Universe:
    """The trajectory ``dump`` (``traj.lammpstrj`` or its stem) of the network in the data file
    ``data`` as an :class:`MDAnalysis.Universe`, with every frame's strain, box, exact positions
    and bond tensions in ``ts.data`` (module docstring).

    Raises :class:`~lmpfiber.errors.DataFileError` when a file is missing or the files
    disagree (numbers of frames, atoms or bonds, time steps).
    """
    files = TrajectoryFiles.of(dump)
    missing = files.missing()
    if missing:
        raise DataFileError(f"trajectory {dump}: missing {', '.join(map(str, missing))}")
    network = read_data(data)
    frames, bonds = read_frames(files.frames), read_bond_frames(files.bonds)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt information")
        u = mda.Universe(os.fspath(data), os.fspath(files.atoms), topology_format="DATA",
                         format="LAMMPSDUMP", atom_style=ATOM_STYLE, dt=1.0,
                         additional_columns=["x", "y", "z"])
    counts = {"atom dump": u.trajectory.n_frames, "bond dump": len(bonds.steps),
              "frames table": len(frames)}
    if len(set(counts.values())) != 1:
        raise DataFileError(f"trajectory {dump}: the files disagree on the number of frames "
                            f"({', '.join(f'{k} {v}' for k, v in counts.items())})")
    if not np.array_equal(bonds.steps, frames["step"]):
        raise DataFileError(f"trajectory {dump}: the bond dump and the frames table disagree on "
                            "the time steps of the frames")
    if u.atoms.n_atoms != network.n_nodes or len(u.bonds) != network.n_bonds or (
            bonds.values.shape[1] != network.n_bonds):
        raise DataFileError(f"trajectory {dump}: its atoms or bonds are not those of {data} "
                            f"({network.n_nodes} nodes, {network.n_bonds} bonds)")
    keys = _bond_keys(network.bonds, network.n_nodes)
    order = _order(keys, _bond_keys(u.bonds.indices, network.n_nodes), os.fspath(data))
    u.trajectory.add_transformations(FrameData(network, frames, bonds, order))
    return u


def frame_data(u: mda.Universe) -> FrameData:
    """The :class:`FrameData` transformation of a Universe from :func:`load_trajectory`."""
    for t in u.trajectory.transformations:
        if isinstance(t, FrameData):
            return t
    raise DataFileError("this Universe was not made by lmpfiber.load_trajectory")


def frame_table(u: mda.Universe) -> pd.DataFrame:
    """The frames table of the trajectory: one row per frame (columns of
    :data:`lmpfiber.io.trajectory_files.FRAME_COLUMNS`)."""
    return frame_data(u).frames


@dataclass(frozen=True)
class FrameState:
    """One frame in lmpfiber's terms: ``network`` (data-file order), ``positions`` (N, dim),
    ``box``, ``gamma``, ``tensions`` (Nb,) in network bond order (force units, tension
    positive) and ``index`` (frame number)."""

    network: Network
    positions: np.ndarray
    box: Box
    gamma: float
    tensions: np.ndarray
    index: int


def frame_state(u: mda.Universe, frame: int) -> FrameState:
    """Frame ``frame`` (negative: from the end) of a Universe from :func:`load_trajectory`."""
    data = frame_data(u)
    n = u.trajectory.n_frames
    if not -n <= frame < n:
        raise ParameterError("frame", f"must be in [{-n}, {n - 1}] (a trajectory of {n} "
                                      f"frames), got {frame}")
    ts = u.trajectory[frame % n]
    return FrameState(data.network, ts.data["positions"].copy(), ts.data["box"],
                      ts.data["gamma"], data.tensions[ts.frame].copy(), ts.frame)
