"""Which code produced a result: a digest of lmpfiber's own source and LAMMPS input decks.

The package version names a release, not an edit: two checkouts of one version can relax a
state differently. The digest names the code itself, the same for a git checkout, an
editable install and a wheel of it, and only the code: a Python file enters as its syntax
tree without docstrings (comments and layout are not in it), a deck as its commands without
comments, so editing documentation does not change it. It is taken once, when lmpfiber is
imported, so files edited while a run goes on do not change the digest its results carry.
"""

from __future__ import annotations

import ast
import hashlib
import re
from pathlib import Path
from typing import Iterable

from .paths import template_dir

_DECK_COMMENT = re.compile(r"#.*$", re.M)


def code_text(path: Path) -> bytes:
    """What of a source file the digest covers: a ``.py`` file's syntax tree with its
    docstrings removed (``ast.dump``), any other file's lines without ``#`` comments,
    trailing blanks and empty lines."""
    text = path.read_text(encoding="utf-8")
    if path.suffix != ".py":
        lines = (line.rstrip() for line in _DECK_COMMENT.sub("", text).splitlines())
        return "\n".join(line for line in lines if line).encode()
    tree = ast.parse(text, filename=str(path))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, annotate_fields=False).encode()


def source_digest(folders: Iterable[tuple[Path, str]]) -> str:
    """First 12 hex digits of the SHA-256 of the files matching each (folder, glob pattern),
    searched recursively: each file's path relative to its folder and its :func:`code_text`,
    sorted.
    Hidden files (editor locks and backups) are skipped, and so are files inside another of
    the folders (a wheel puts the decks inside the package)."""
    folders = tuple((Path(root), pattern) for root, pattern in folders)
    h = hashlib.sha256()
    for root, pattern in folders:
        for path in sorted(root.rglob(pattern)):
            if (not path.is_file() or path.name.startswith(".")
                    or any(root in other.parents and other in path.parents
                           for other, _ in folders)):  # inside a folder nested in root
                continue
            h.update(path.relative_to(root).as_posix().encode() + b"\0")
            h.update(code_text(path) + b"\0")
    return h.hexdigest()[:12]


def code_folders() -> tuple[tuple[Path, str], ...]:
    """The (folder, pattern) pairs :func:`code_digest` covers: the package's Python sources
    and the decks (``templates/*.lmp``)."""
    return ((Path(__file__).parent, "*.py"),
            (template_dir(), "*.lmp"))


_DIGEST = source_digest(code_folders())


def code_digest() -> str:
    """:func:`source_digest` of :func:`code_folders`, as they were when lmpfiber was
    imported."""
    return _DIGEST
