"""Append-only journal of a protocol run, so that a killed run resumes where it stopped.

Every relaxed state of :func:`lmpfiber.protocol.run_sample` / ``critical_strain`` is appended
as one entry (its :class:`~lmpfiber.engines.base.StepResult`, rigidity, table row, bond
tensions and the engine's saved state), flushed and fsynced. A rerun with the same journal
*replays* the entries instead of relaxing again: each request of the protocol is answered by
the next entry, whose engine state is restored, so the protocol's decisions, and hence the
result, are those of an uninterrupted run; after the last entry the run goes on relaxing. The
journal's first entry, its header, names the run (protocol settings, directions, network
fingerprint, engine description, lmpfiber and LAMMPS versions); a journal with another header
is refused (:class:`~lmpfiber.errors.SettingsMismatchError`). A step that failed
(``ConvergenceError``) is journaled too and fails again on replay, so the run goes on as it did.

The file holds data only: a sequence of frames, each ``LMPJ``, the payload's length (8 bytes,
little endian) and SHA-256, then the payload, the :mod:`lmpfiber.io.data_codec` archive (JSON +
``.npz``, read with ``allow_pickle=False``) of the header or of one entry. Opening it never runs
code from it. A torn last frame (a kill while writing it) is cut off with a warning on the
``lmpfiber`` logger; a damaged frame with whole frames after it, a foreign file or a journal in
the pickled format of earlier versions is a :class:`~lmpfiber.errors.DataFileError`. The header
is written atomically.

Each entry carries the :func:`~lmpfiber.provenance.code_digest` of the code that relaxed it:
the header holds the run's settings, not its code, so a journal may be resumed by edited
code; that is allowed, with a :class:`~lmpfiber.errors.MixedCodeWarning`, and the entries say
which state which code made.
"""

from __future__ import annotations

import hashlib
import logging
import os
import struct
import warnings
from collections import deque
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import DataFileError, MixedCodeWarning, SettingsMismatchError
from ..io.atomic import atomic_path
from ..io.data_codec import decode, encode
from ..physics.network import Network
from ..provenance import code_digest

UNRECORDED = "unrecorded"  # the code of an entry written before entries named it
#: Frame head: magic, payload length, payload SHA-256.
_HEAD = struct.Struct("<4sQ32s")
_MAGIC = b"LMPJ"
_log = logging.getLogger("lmpfiber")


def fingerprint(network: Network) -> str:
    """SHA-256 of a network's positions, box, bonds and rest lengths (hex)."""
    h = hashlib.sha256()
    for a in (network.positions, network.box.matrix, network.bonds, network.rest_lengths):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _frame(value: Any) -> bytes:
    payload = encode(value)
    return _HEAD.pack(_MAGIC, len(payload), hashlib.sha256(payload).digest()) + payload


def _payload(data: bytes, offset: int) -> bytes | None:
    """The payload of the whole, intact frame at ``offset``, else None."""
    if offset + _HEAD.size > len(data):
        return None
    magic, size, digest = _HEAD.unpack_from(data, offset)
    payload = data[offset + _HEAD.size: offset + _HEAD.size + size]
    if magic != _MAGIC or len(payload) != size or hashlib.sha256(payload).digest() != digest:
        return None
    return payload


def _frames(path: Path, data: bytes) -> tuple[list[bytes], int]:
    """The intact frames' payloads and the byte offset after the last one; a damaged frame
    followed by an intact one is a :class:`DataFileError`."""
    if not data:
        raise DataFileError("empty file, not an lmpfiber journal", path=path)
    if data[:1] == b"\x80":
        raise DataFileError("a journal in the pickled format of earlier lmpfiber versions; "
                            "it is not read, since unpickling can run code: remove it (lmpfiber "
                            "sample: --force) and run again", path=path)
    payloads, offset = [], 0
    while offset < len(data):
        payload = _payload(data, offset)
        if payload is None:
            later = data.find(_MAGIC, offset + 1)
            while later != -1:
                if _payload(data, later) is not None:
                    raise DataFileError(f"damaged at byte {offset} (entry {len(payloads)}), "
                                        "with intact entries after it: remove it (lmpfiber "
                                        "sample: --force) and run again", path=path)
                later = data.find(_MAGIC, later + 1)
            break
        payloads.append(payload)
        offset += _HEAD.size + len(payload)
    if not payloads:
        raise DataFileError("not an lmpfiber journal (no readable header)", path=path)
    return payloads, offset


def read_journal(path: str | os.PathLike) -> tuple[Any, list[dict[str, Any]]]:
    """The header and entries of the journal at ``path`` (a torn last frame left out)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise DataFileError(f"cannot read: {exc.strerror or exc}", path=path) from None
    payloads, _ = _frames(path, data)
    values = [decode(p, f"{path} entry {k}") for k, p in enumerate(payloads)]
    return values[0], values[1:]


def write_journal(path: str | os.PathLike, header: Any,
                  entries: list[dict[str, Any]] = ()) -> None:
    """Write a journal of ``header`` and ``entries`` (as given: no code stamp) atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(b"".join(_frame(v) for v in [header, *entries]))


class Journal:
    """The journal file at ``path`` of the run described by ``header`` (a dict of data values,
    compared with ``==`` after ``complete`` fills in what an older writer left out); created
    if missing, else read (``replay`` holds its entries)."""

    def __init__(self, path: str | os.PathLike, header: dict[str, Any],
                 complete: Callable[[Any], Any] | None = None):
        self.path = Path(path)
        self.replay: deque[dict[str, Any]] = deque()
        if not self.path.exists():
            write_journal(self.path, header)
            return
        data = self.path.read_bytes()
        payloads, good = _frames(self.path, data)
        found = decode(payloads[0], f"{self.path} header")
        if (found if complete is None else complete(found)) != header:
            raise SettingsMismatchError(
                "journal", f"{self.path} belongs to another run (its header, the protocol, "
                "directions, network, engine or versions, differs); remove it (lmpfiber "
                "sample: --force) or give another path", value=str(self.path))
        entries = [decode(p, f"{self.path} entry {k}") for k, p in enumerate(payloads[1:], 1)]
        if good < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(good)
            _log.warning("%s: cut off a torn last entry (%d bytes, a kill while it was "
                         "written)", self.path, len(data) - good)
        self.replay.extend(entries)
        _log.info("%s: resuming, %d relaxed states journaled are replayed", self.path,
                  len(entries))
        others = sorted({e.get("code", UNRECORDED) for e in entries} - {code_digest()})
        if others:
            warnings.warn(f"{self.path}: resumed by lmpfiber code {code_digest()}, but "
                          f"states in it were relaxed by code {', '.join(others)} (a "
                          "table's code column says which)", MixedCodeWarning, stacklevel=4)

    def append(self, entry: dict[str, Any]) -> None:
        """Add one relaxed state, stamped with this code's digest as ``code`` (durable when
        this returns)."""
        frame = _frame({**entry, "code": code_digest()})
        with open(self.path, "ab") as f:
            f.write(frame)
            f.flush()
            os.fsync(f.fileno())
