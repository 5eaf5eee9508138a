"""Append-only journal of a protocol run, so that a killed run resumes where it stopped.

Every relaxed state of :func:`lmpfiber.protocol.run_sample` / ``critical_strain`` is appended
as one pickled entry (its :class:`~lmpfiber.engines.base.StepResult`, rigidity, table row, bond
tensions and the engine's saved state), flushed and fsynced. A rerun with the same journal
*replays* the entries instead of relaxing again: each request of the protocol is answered by
the next entry, whose engine state is restored, so the protocol's decisions, and hence the
result, are those of an uninterrupted run; after the last entry the run goes on relaxing. The
journal's first entry, its header, names the run (protocol settings, directions, network
fingerprint, engine description, lmpfiber and LAMMPS versions); a journal with another header
is refused. A torn last entry (a kill while writing) is dropped on opening; the header is
written atomically. A step that failed (``ConvergenceError``) is journaled too and fails
again on replay, so the run goes on as it did.

Each entry carries the :func:`~lmpfiber.provenance.code_digest` of the code that relaxed it:
the header holds the run's settings, not its code, so a journal may be resumed by edited
code; that is allowed, with a :class:`~lmpfiber.errors.MixedCodeWarning`, and the entries say
which state which code made.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import warnings
from collections import deque
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import MixedCodeWarning, ParameterError
from ..physics.network import Network
from ..provenance import code_digest


UNRECORDED = "unrecorded"  # the code of an entry written before entries named it


def fingerprint(network: Network) -> str:
    """SHA-256 of a network's positions, box, bonds and rest lengths (hex)."""
    h = hashlib.sha256()
    for a in (network.positions, network.box.matrix, network.bonds, network.rest_lengths):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


class Journal:
    """The journal file at ``path`` of the run described by ``header`` (a picklable dict
    compared with ``==``, after ``complete`` fills in what an older writer left out); created
    if missing, else read (``replay`` holds its entries)."""

    def __init__(self, path: str | os.PathLike, header: dict[str, Any],
                 complete: Callable[[Any], Any] | None = None):
        self.path = Path(path)
        self.replay: deque[dict[str, Any]] = deque()
        if self.path.exists():
            found, entries, good = self._read()
            if (found if complete is None else complete(found)) != header:
                raise ParameterError("journal", f"{self.path} belongs to another run (its "
                                     "header, the protocol, directions, network, engine or "
                                     "versions, differs); remove it (lmpfiber sample: "
                                     "--force) or give another path")
            self.replay.extend(entries)
            with open(self.path, "r+b") as f:  # drop a torn last entry
                f.truncate(good)
            others = sorted({e.get("code", UNRECORDED) for e in entries} - {code_digest()})
            if others:
                warnings.warn(f"{self.path}: resumed by lmpfiber code {code_digest()}, but "
                              f"states in it were relaxed by code {', '.join(others)} (a "
                              "table's code column says which)", MixedCodeWarning, stacklevel=4)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            partial = self.path.with_name(self.path.name + ".tmp")
            with open(partial, "wb") as f:
                pickle.dump(header, f, protocol=pickle.HIGHEST_PROTOCOL)
                f.flush()
                os.fsync(f.fileno())
            os.replace(partial, self.path)

    def _read(self) -> tuple[Any, list, int]:
        """(header, entries, byte offset after the last complete entry)."""
        entries, header, good = [], None, 0
        with open(self.path, "rb") as f:
            try:
                header = pickle.load(f)
                good = f.tell()
                while True:
                    entries.append(pickle.load(f))
                    good = f.tell()
            except (EOFError, pickle.UnpicklingError):  # the end, or a torn last entry
                pass
        if header is None:
            raise ParameterError("journal", f"{self.path} is not a journal (no readable "
                                            "header); remove it or give another path")
        return header, entries, good

    def append(self, entry: dict[str, Any]) -> None:
        """Add one relaxed state, stamped with this code's digest as ``code`` (durable when
        this returns)."""
        with open(self.path, "ab") as f:
            pickle.dump({**entry, "code": code_digest()}, f, protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())
