"""Output files: checked before any computing, written atomically.

Every file lmpfiber writes goes through :func:`atomic_path`: the content goes to a hidden
temporary file in the same folder (``.<name>.<random>.tmp<suffix>``, the suffix kept so that
writers choosing a format by suffix see the right one), which is fsynced and renamed over the
target, so a killed writer leaves the old file or the new one, never a torn one. The rule for
folders is the same everywhere: a missing output folder is created (with its parents).
:func:`check_output` tells, before a run starts, whether an output can be written.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import uuid
from pathlib import Path
from typing import Iterator

from ..errors import ParameterError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (its folder created if missing); on success it
    is fsynced and renamed over ``path``, on any exception it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp{path.suffix}")
    try:
        yield tmp
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, LF line ends) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)


def check_output(path: str | os.PathLike, name: str = "output", *, folder: bool = False,
                 suffixes: tuple[str, ...] | None = None) -> Path:
    """``path`` if lmpfiber can write it, else a :class:`ParameterError` named ``name``.

    A file (``folder`` False) must not name an existing folder and, with ``suffixes``, must
    end in one of them; a folder must not name an existing file. The nearest existing folder
    on the way must be a folder that a file can be created in (tried, not guessed from
    permission bits, which do not bind root). Missing folders are fine: writing creates them.
    """
    path = Path(path)
    if not folder and path.is_dir():
        raise ParameterError(name, f"{path} is a folder; name a file in it", value=str(path))
    if folder and path.exists() and not path.is_dir():
        raise ParameterError(name, f"{path} is a file, not a folder", value=str(path))
    if suffixes is not None and not folder and path.suffix.lower() not in suffixes:
        raise ParameterError(name, f"{path} must end in {', '.join(suffixes)}",
                             value=str(path), allowed=", ".join(suffixes))
    parent = path if folder else path.parent
    parent = parent.absolute()
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ParameterError(name, f"cannot write {path}: {parent} is a file, not a folder",
                             value=str(path))
    try:
        fd, probe = tempfile.mkstemp(prefix=".lmpfiber-probe-", dir=parent)
    except OSError as exc:
        raise ParameterError(name, f"cannot write {path}: folder {parent} is not writable "
                                   f"({exc.strerror or exc})", value=str(path)) from None
    os.close(fd)
    os.unlink(probe)
    return path
