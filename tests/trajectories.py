"""A small sheared trajectory for the tests: the driver's own states beside its dump."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.models import triangular
from lmpfiber.observables import bond_tensions
from lmpfiber.physics.network import Box, Network
from lmpfiber.protocol.quasistatic import strain_grid, sweep


@dataclass
class Sheared:
    """A sweep run with a dump: the dump's path, the network and, per frame, what the driver
    held (positions, box, bond tensions)."""

    dump: Path
    data: Path
    network: Network
    table: pd.DataFrame = None
    positions: list[np.ndarray] = field(default_factory=list)
    boxes: list[Box] = field(default_factory=list)
    tensions: list[np.ndarray] = field(default_factory=list)


def sheared(folder: Path, *, W: int = 10, seed: int = 2, gamma_max: float = 0.5,
            dgamma: float = 0.05) -> Sheared:
    """Triangular W x W, z = 3.3, sheared to ``gamma_max``: a frame of every relaxed state."""
    net = triangular(W=W, z=3.3, seed=seed)
    out = Sheared(folder / "traj.lammpstrj", folder / "traj.data", net)
    with LammpsShear(net, dump=out.dump) as sim:
        def record(row: dict) -> None:
            sim.write_frame()
            out.positions.append(sim.positions())
            out.boxes.append(sim.box)
            out.tensions.append(bond_tensions(net, out.positions[-1], sim.box))

        out.table = sweep(sim, strain_grid(gamma_max, dgamma), progress=record)
    return out
