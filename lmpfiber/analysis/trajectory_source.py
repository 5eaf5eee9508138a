"""The frames of a trajectory with what each frame is: from a sample record or a dump.

:func:`open_frames` takes a sample record (``<stem>.json`` written with ``--dump``: the record
names its trajectory and the table row of every frame) or a trajectory (``traj.lammpstrj``,
its data file ``traj.data`` or given). Its :class:`Frames` holds the MDAnalysis Universe
(:func:`lmpfiber.load_trajectory`) and ``info``, one row per frame: gamma, gamma_c, excess,
K, direction, phase (and, from a record, every column of its table). From a dump, K is the
differential modulus along the frames (:func:`sweep_moduli`) and
gamma_c is the one given (NaN if none).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import MDAnalysis as mda
import numpy as np
import pandas as pd

from ..errors import DataFileError, ParameterError
from ..io.trajectory_files import TrajectoryFiles
from ..physics.conventions import shear_component
from ..physics.shear import differential_modulus
from ..records import read_record
from .trajectory import FrameState, frame_state, frame_table, load_trajectory


@dataclass(frozen=True)
class Frames:
    """A trajectory (``universe``) and one row of ``info`` per frame."""

    universe: mda.Universe
    info: pd.DataFrame

    def __len__(self) -> int:
        return len(self.info)

    def state(self, frame: int) -> FrameState:
        """Frame ``frame`` as lmpfiber objects (:func:`lmpfiber.analysis.trajectory.frame_state`)."""
        return frame_state(self.universe, frame)


def open_frames(source: str | os.PathLike, *, data: str | os.PathLike | None = None,
                gamma_c: float | None = None) -> Frames:
    """The frames of a sample record (``.json``) or of a trajectory (``traj.lammpstrj`` or its
    stem; ``data`` defaults to ``traj.data``, ``gamma_c`` to NaN)."""
    source = Path(source)
    if source.suffix == ".json":
        return _record_frames(source)
    files = TrajectoryFiles.of(source)
    u = load_trajectory(files.data if data is None else data, files.atoms)
    table = frame_table(u)
    dim = int(u.trajectory.ts.data["positions"].shape[1])
    gamma = table["gamma"].to_numpy()
    sigma = table[f"sigma_{shear_component(dim)}"].to_numpy()
    direction = int(np.sign(gamma[-1] - gamma[0])) or 1
    gc = math.nan if gamma_c is None else float(gamma_c)
    info = pd.DataFrame({"frame": table["frame"], "gamma": gamma, "gamma_c": gc,
                         "excess": direction * (gamma - gc), "K": sweep_moduli(gamma, sigma),
                         "direction": direction, "phase": "sweep"})
    return Frames(u, info)


def _record_frames(path: Path) -> Frames:
    record = read_record(path)
    entry = record.metadata.get("trajectory")
    if not entry:
        raise DataFileError(f"{path}: the record names no trajectory (run the sample with "
                            "--dump)")
    dump, data = ((path.parent / entry[key]) for key in ("dump", "data"))
    u = load_trajectory(data, dump)
    rows = list(entry["rows"])
    info = record.table.iloc[rows].reset_index(drop=True)
    gamma = frame_table(u)["gamma"].to_numpy()
    if len(info) != len(gamma) or not np.array_equal(info["gamma"].to_numpy(), gamma):
        raise DataFileError(f"{path}: its trajectory {dump} does not hold the states of the "
                            "table rows it names (strains differ)")
    info.insert(0, "frame", np.arange(len(info)))
    return Frames(u, info)


def sweep_moduli(gamma: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """K = d sigma / d gamma along frames, per run of frames sheared one way (a new run
    starts where the strain turns back), :func:`~lmpfiber.physics.shear.differential_modulus`
    on each run (NaN for a run of one frame)."""
    gamma, sigma = np.asarray(gamma, dtype=float), np.asarray(sigma, dtype=float)
    K = np.full(len(gamma), np.nan)
    step = np.sign(np.diff(gamma))
    turns = [i + 1 for i in range(1, len(step)) if step[i] != step[i - 1]]
    for lo, hi in zip([0] + turns, turns + [len(gamma)]):
        if hi - lo >= 2:
            K[lo:hi] = differential_modulus(gamma[lo:hi], sigma[lo:hi])
    return K


def critical_pairs(info: pd.DataFrame, direction: int = 1) -> dict[str, tuple[int, int]]:
    """Frame pairs (k, k + 1) of one direction for the nonaffine fields of Fig. A5: ``below``
    (the last pair with both frames below gamma_c), ``at`` (the first pair with both above
    it: in a sample, the first two sweep states, gamma_c + 1e-6 and + 1.33e-6) and ``above``
    (a later pair above gamma_c, its excess nearest 1e-2). Pairs that the frames do not have
    are left out; none without gamma_c."""
    if direction not in (1, -1):
        raise ParameterError("direction", f"must be +1 or -1, got {direction!r}")
    e = info["excess"].to_numpy(dtype=float)
    same = info["direction"].to_numpy() == direction
    k = np.flatnonzero(same[:-1] & same[1:] & np.isfinite(e[:-1]) & np.isfinite(e[1:]))
    pairs: dict[str, tuple[int, int]] = {}
    below = k[e[k + 1] <= 0]
    if below.size:
        pairs["below"] = (int(below[-1]), int(below[-1]) + 1)
    above = k[e[k] > 0]
    if above.size:
        pairs["at"] = (int(above[0]), int(above[0]) + 1)
    if above.size > 1:
        best = above[1:][np.argmin(np.abs(np.log10(e[above[1:]]) + 2))]
        pairs["above"] = (int(best), int(best) + 1)
    return pairs
