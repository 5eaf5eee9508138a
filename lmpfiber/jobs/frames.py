"""Which relaxed states of a sample become frames of its trajectory (``SampleJob.run(dump=)``).

Central forces: the relaxed gamma = 0 state, the floppy bracketing states (the quasi-static
approach to gamma_c) and the sweep states (the first is the critical state, gamma_c + 1e-6),
per direction. Bending: the bending engine's states (gamma = 0, below and above gamma_c).
With ``every`` = k, every k-th state of each (direction, phase) run from its first, so the
critical state is always a frame. The trajectory's frames are in the order relaxed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable

from ..engines.lammps import LammpsShear
from ..errors import check_integer

#: Phases whose states become frames.
CENTRAL_PHASES = frozenset({"initial", "bracketing", "sweep"})
BENDING_PHASES = frozenset({"initial", "below", "above"})


class SampleFrames:
    """``on_step`` of a sample run that writes the chosen states to ``engine``'s trajectory
    (then calls ``on_step``); ``rows`` holds the record's table row of every frame."""

    def __init__(self, engine: LammpsShear, every: int = 1, *, bending: bool = False,
                 on_step: Callable[[dict], None] | None = None):
        self.engine = engine
        self.every = check_integer("dump_every", every, 1)
        self.bending = bending
        self.on_step = on_step
        self.rows: list[int] = []
        self._row = -1        # table row of the last state (of the runner whose table is kept)
        self._initials = 0    # a bending sample relaxes gamma = 0 twice: central, then bending
        self._run: tuple = ()
        self._count = 0

    def __call__(self, row: dict) -> None:
        self._take(row)
        if self.on_step is not None:
            self.on_step(row)

    def _take(self, row: dict) -> None:
        if row["phase"] == "initial":
            self._initials += 1
            if self.bending and self._initials == 2:
                self._row = -1  # the bending runner's table starts here
        self._row += 1
        if self.bending and self._initials < 2:
            return
        phases = BENDING_PHASES if self.bending else CENTRAL_PHASES
        if row["phase"] not in phases or (row["phase"] == "bracketing" and row["rigid"]):
            return
        run = (row["direction"], row["phase"])
        self._count = self._count + 1 if run == self._run else 0
        self._run = run
        if self._count % self.every == 0:
            self.engine.write_frame()
            self.rows.append(self._row)

    def entry(self) -> dict[str, Any]:
        """The record metadata of the trajectory: its atom dump and data file (absolute
        paths), ``every`` and the table row of each frame (``rows``)."""
        files = self.engine.trajectory
        return {"dump": str(files.atoms.resolve()), "data": str(files.data.resolve()),
                "every": self.every, "rows": list(self.rows)}


def relative_entry(entry: dict[str, Any], folder: str | os.PathLike) -> dict[str, Any]:
    """A trajectory ``entry`` with its paths relative to the record's ``folder``."""
    base = Path(folder).resolve()
    return {**entry, **{key: os.path.relpath(entry[key], base) for key in ("dump", "data")}}
