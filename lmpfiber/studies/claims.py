"""Atomic claims on records, so that two runs on one store never compute the same record.

A claim is the lock file ``<stem>.lock`` beside the record, created with
``O_CREAT | O_EXCL`` (only one creator succeeds, on a local or an NFS file system) and holding
its owner as JSON: host, process id and the process's start time, and a random token. While
the sample runs, a heartbeat touches the file every ``stale_after / 10`` seconds.

A claim is *stale*, and may be taken over, when its owner cannot be running: on the same host,
its process is gone (or the process id now belongs to a process started later); on another
host, or when its owner cannot be read, its file was not touched for ``stale_after`` seconds.
Taking over a stale claim is itself guarded: the taker holds ``<stem>.lock.break`` (again
``O_EXCL``), checks that the lock still holds the stale owner's bytes, removes it and claims
anew, so two takers cannot both succeed.
"""

from __future__ import annotations

import json
import os
import socket
import threading
import time
import uuid
from dataclasses import asdict, dataclass
from pathlib import Path

import psutil

#: Seconds without a heartbeat after which a claim from another host is stale.
STALE_AFTER = 600.0
#: Seconds after which a breaker's guard file is taken for one left by a killed process.
_BREAK_STALE = 60.0


@dataclass(frozen=True)
class Owner:
    """Who holds a claim: ``host``, ``pid``, ``started`` (the process's start time, s since
    the epoch), ``token`` (random hex) and ``claimed`` (when, s since the epoch)."""

    host: str
    pid: int
    started: float
    token: str
    claimed: float

    @classmethod
    def me(cls) -> "Owner":
        pid = os.getpid()
        return cls(socket.gethostname(), pid, psutil.Process(pid).create_time(),
                   uuid.uuid4().hex, time.time())

    def running(self) -> bool:
        """True unless this host's process ``pid`` is gone or is a later process."""
        try:
            return abs(psutil.Process(self.pid).create_time() - self.started) < 1.0
        except psutil.Error:
            return False


def read_owner(path: Path) -> tuple[Owner | None, bytes, float] | None:
    """(owner or None if unreadable, the file's bytes, its mtime) of the lock ``path``; None
    if there is no lock."""
    try:
        data, mtime = path.read_bytes(), path.stat().st_mtime
    except FileNotFoundError:
        return None
    try:
        return Owner(**json.loads(data)), data, mtime
    except (ValueError, TypeError):
        return None, data, mtime


def is_stale(owner: Owner | None, mtime: float, stale_after: float = STALE_AFTER) -> bool:
    """Whether a claim's owner cannot be running (module docstring)."""
    if owner is not None and owner.host == socket.gethostname():
        return not owner.running()
    return time.time() - mtime > stale_after


def _create(path: Path, owner: Owner) -> bool:
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    try:
        os.write(fd, json.dumps(asdict(owner)).encode())
        os.fsync(fd)
    finally:
        os.close(fd)
    return True


def _take_over(path: Path, seen: bytes) -> bool:
    """Remove the stale lock ``path`` if it still holds ``seen``, under the breaker's guard;
    False if another process is taking it over."""
    guard = path.with_name(path.name + ".break")
    try:
        fd = os.open(guard, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        try:
            if time.time() - guard.stat().st_mtime > _BREAK_STALE:
                guard.unlink()
        except FileNotFoundError:
            pass
        return False
    try:
        if path.read_bytes() == seen:
            path.unlink()
        return True
    except FileNotFoundError:
        return True
    finally:
        os.close(fd)
        guard.unlink(missing_ok=True)


class Claim:
    """A held claim on ``path`` (use :func:`claim`); a context manager that beats the
    heartbeat while open and releases the claim on exit."""

    def __init__(self, path: Path, owner: Owner, stale_after: float):
        self.path, self.owner, self.stale_after = path, owner, stale_after
        self._stop = threading.Event()
        self._beat = threading.Thread(target=self._heartbeat, daemon=True,
                                      name=f"heartbeat {path.name}")

    def _heartbeat(self) -> None:
        while not self._stop.wait(self.stale_after / 10):
            try:
                os.utime(self.path)
            except FileNotFoundError:
                return

    def __enter__(self) -> "Claim":
        self._beat.start()
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def release(self) -> None:
        """Stop the heartbeat and remove the lock if it is still this claim's."""
        self._stop.set()
        found = read_owner(self.path)
        if found is not None and found[0] == self.owner:
            self.path.unlink(missing_ok=True)


def claim(path: str | os.PathLike, stale_after: float = STALE_AFTER
          ) -> tuple[Claim | None, Owner | None]:
    """Try to claim the lock ``path``: (the claim, None), or (None, the live owner holding
    it; None when its owner cannot be read or another process is taking it over)."""
    path = Path(path)
    owner = Owner.me()
    for _ in range(2):  # the second try follows the removal of a stale lock
        if _create(path, owner):
            return Claim(path, owner, stale_after), None
        found = read_owner(path)
        if found is None:
            continue  # released meanwhile
        holder, data, mtime = found
        if not is_stale(holder, mtime, stale_after) or not _take_over(path, data):
            return None, holder
    return None, None
