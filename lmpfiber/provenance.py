"""Which code produced a result: a digest of lmpfiber's own source and LAMMPS input decks.

The package version names a release, not an edit: two checkouts of one version can relax a
state differently. The digest names the code itself, installed or not a git checkout.
"""

from __future__ import annotations

import functools
import hashlib
from importlib import resources
from pathlib import Path
from typing import Iterable


def source_digest(folders: Iterable[tuple[Path, str]]) -> str:
    """First 12 hex digits of the SHA-256 of the files matching each (folder, glob pattern),
    searched recursively: each file's path relative to its folder and its bytes, sorted."""
    h = hashlib.sha256()
    for root, pattern in folders:
        for path in sorted(Path(root).rglob(pattern)):
            h.update(path.relative_to(root).as_posix().encode() + b"\0")
            h.update(path.read_bytes() + b"\0")
    return h.hexdigest()[:12]


@functools.cache
def code_digest() -> str:
    """:func:`source_digest` of the lmpfiber Python sources and the LAMMPS decks
    (``templates/*.lmp``) this interpreter runs."""
    return source_digest(code_folders())


def code_folders() -> tuple[tuple[Path, str], ...]:
    """The (folder, pattern) pairs :func:`code_digest` covers."""
    return ((Path(__file__).parent, "*.py"),
            (Path(str(resources.files("lmpfiber.templates"))), "*.lmp"))
