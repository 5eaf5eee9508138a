"""Sample records: one tidy Parquet table per sample plus a JSON metadata file.

A record ``<stem>.json`` in a folder is the metadata; it names its table,
``<stem>.<first 16 hex digits of its SHA-256>.parquet``, and holds the table's full SHA-256.
Writing goes table first, then the JSON (each atomically, :mod:`lmpfiber.io.atomic`), then
removes the superseded table: a run killed at any point leaves the old record (old JSON and
its table, still present) or none, never a JSON with a torn or foreign table.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import DataFileError, ParameterError
from ..io.atomic import atomic_path, write_text_atomic

#: Version of the record layout, stored in every record as ``format``.
RECORD_FORMAT = 1


@dataclass(frozen=True)
class Record:
    """A sample record as read back: the table and the metadata dict."""

    table: pd.DataFrame
    metadata: dict[str, Any]

    @property
    def kappa(self) -> float:
        """Bending rigidity of the record's sweeps (energy x length); 0 for central forces."""
        return float(self.metadata.get("bending", {}).get("kappa", 0.0))


def plain(value: Any) -> Any:
    """JSON-ready copy: numpy scalars/arrays to Python, NaN/inf to None, int keys to str."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _table_name(stem: str, sha: str) -> str:
    return f"{stem}.{sha[:16]}.parquet"


def _json_path(path: str | os.PathLike) -> Path:
    path = Path(path)
    if path.suffix != ".json":
        raise ParameterError("path", f"a record is named <stem>.json, got {path}")
    return path


def write_record(path: str | os.PathLike, table: pd.DataFrame, metadata: dict[str, Any]) -> Path:
    """Write ``table`` and ``metadata`` as the record ``path`` (``<stem>.json``); return it."""
    path = _json_path(path)
    buffer = io.BytesIO()
    table.to_parquet(buffer, engine="pyarrow", index=False)
    data = buffer.getvalue()
    sha = hashlib.sha256(data).hexdigest()
    table_path = path.with_name(_table_name(path.stem, sha))
    with atomic_path(table_path) as tmp:
        tmp.write_bytes(data)
    meta = {**plain(metadata), "format": RECORD_FORMAT,
            "table": {"file": table_path.name, "sha256": sha, "rows": len(table)}}
    write_text_atomic(path, json.dumps(meta, indent=1, allow_nan=False) + "\n")
    pattern = re.compile(re.escape(path.stem) + r"\.[0-9a-f]{16}\.parquet")
    for old in path.parent.iterdir():
        if old.name != table_path.name and pattern.fullmatch(old.name):
            old.unlink(missing_ok=True)
    return path


def read_record(path: str | os.PathLike) -> Record:
    """Read a record; :class:`DataFileError` (naming the file) if it is missing or damaged."""
    path = _json_path(path)
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
        entry = meta["table"]
        table_path = path.with_name(entry["file"])
        data = table_path.read_bytes()
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataFileError(f"{path}: not a readable lmpfiber record ({exc})") from None
    if hashlib.sha256(data).hexdigest() != entry["sha256"]:
        raise DataFileError(f"{table_path}: SHA-256 does not match the one in {path.name}")
    return Record(pd.read_parquet(io.BytesIO(data), engine="pyarrow"), meta)


def record_exists(path: str | os.PathLike) -> bool:
    """True when ``path`` is a complete, intact record."""
    try:
        read_record(path)
    except DataFileError:
        return False
    return True
