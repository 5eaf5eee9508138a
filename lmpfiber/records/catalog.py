"""The tidy table of many sample records: :func:`load_records`, read through ``pyarrow.dataset``.

One row per relaxed state of a sample *and direction*: the initial (gamma = 0) state, shared by
both directions, appears once under each direction, with that direction's gamma_c, K_c and
excess; every other state once. The columns (``docs/studies.md``):

* the sample: ``statepoint`` (the id of a study store's statepoint folder, else None),
  ``model``, ``W``, ``seed``, ``z`` (the target, NaN if undiluted), the model's options (e.g.
  ``phantom``), ``dim``, ``kappa``, ``mu``, ``rho`` (length density sum(l0) / volume,
  :attr:`~lmpfiber.physics.network.Network.length_density`), ``z_network`` (2 Nb / N),
  ``z_crosslinks``, ``n_nodes``, ``n_bonds``;
* the direction: ``direction`` (+1, -1), ``gamma_c`` (signed), ``K_c``;
* the state: every column of the record table (``docs/records.md``: ``phase``, ``gamma``,
  ``excess``, ``energy``, ``sigma_xx`` ..., ``K``, ``psi``, ``M1`` .. ``M3``, ``dGamma``,
  ``converged``, ``rigid``, ``iterations``, ``cpu_seconds``, ``code`` ...) and ``sigma``, the
  driven shear stress (sigma_xy in 2D, sigma_xz in 3D).

A record of a folder is *finished* when its ``<stem>.json`` and the table it names exist
(:func:`finished_records`); a table whose JSON is not written yet is a record being written and
is left out. Reading thousands of small Parquet files costs milliseconds each, so every folder
keeps a catalog, ``catalog.parquet``: the tidy rows of its records, with the names of the
record tables it holds in its schema metadata. :func:`refresh` brings a folder's catalog up to
date (adding new records, rebuilt when a record was replaced or removed); :func:`load_records`
refreshes the catalogs it reads, then scans them all as one dataset.
"""

from __future__ import annotations

import json
import math
import os
import re
import warnings
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from ..errors import DataFileError, ParameterError
from ..io.atomic import atomic_path
from .record import Record, read_record

#: A folder's catalog of its records' tidy rows.
CATALOG = "catalog.parquet"
#: A folder holding this file is a statepoint of a study store; its name is the statepoint id.
STATEPOINT_FILE = "statepoint.json"
#: Key of the catalog's schema metadata listing the record tables it holds (JSON list).
MANIFEST_KEY = b"lmpfiber.records"

_TABLE = re.compile(r"(?P<stem>.+)\.[0-9a-f]{16}\.parquet")
#: Entries of a record's ``network`` metadata that are measured, not generator arguments.
_MEASURED = ("n_nodes", "n_bonds", "z_network", "z_crosslinks", "dim", "box", "length_density")


def finished_records(folder: str | os.PathLike) -> dict[str, str]:
    """The finished records of ``folder``: stem -> the file name of its table.

    A stem with its JSON and one table is finished; with two tables (a rewrite killed before
    it removed the old one) the JSON says which; a table without JSON is being written."""
    folder = Path(folder)
    names = {e.name for e in os.scandir(folder) if e.is_file()}
    tables: dict[str, list[str]] = {}
    for name in names:
        match = _TABLE.fullmatch(name)
        if match:
            tables.setdefault(match["stem"], []).append(name)
    found = {}
    for stem, files in sorted(tables.items()):
        if f"{stem}.json" not in names:
            continue
        if len(files) > 1:
            try:
                files = [json.loads((folder / f"{stem}.json").read_text())["table"]["file"]]
            except (OSError, ValueError, KeyError, TypeError):
                continue
        found[stem] = files[0]
    return found


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


def _sample_columns(meta: dict[str, Any], kappa: float, statepoint: str | None) -> dict:
    """The per-sample columns of a record's metadata, in table order."""
    net = meta["network"]
    W = net["W"]
    options = {k: v for k, v in net.items()
               if k not in ("model", "W", "seed", "z") + _MEASURED}
    return {"statepoint": statepoint, "model": net["model"],
            "W": int(W) if float(W).is_integer() else float(W), "seed": int(net["seed"]),
            "z": _number(net.get("z")), **options, "dim": int(net["dim"]),
            "kappa": float(kappa), "mu": float(meta["engine"]["mu"]),
            "rho": _number(net.get("length_density")), "z_network": float(net["z_network"]),
            "z_crosslinks": _number(net.get("z_crosslinks")), "n_nodes": int(net["n_nodes"]),
            "n_bonds": int(net["n_bonds"])}


def tidy_frame(records: list[Record], statepoint: str | None = None) -> pd.DataFrame:
    """Records' rows in the tidy form of :func:`load_records`, in one table (``statepoint``:
    the id to put in its column)."""
    if not records:
        return pd.DataFrame()
    rows = pd.concat([r.table for r in records], ignore_index=True)
    rows["_record"] = np.repeat(np.arange(len(records)), [len(r.table) for r in records])
    rows["_order"] = np.arange(len(rows))
    critical = pd.DataFrame(
        [(i, int(d), _number(c["gamma_c"]), _number(c["K_c"]))
         for i, r in enumerate(records) for d, c in r.metadata["critical"].items()],
        columns=["_record", "direction", "gamma_c", "K_c"])
    initial = rows[rows["direction"] == 0].drop(columns=["direction", "gamma_c"]).merge(
        critical, on="_record")
    initial["excess"] = initial["direction"] * (initial["gamma"] - initial["gamma_c"])
    states = rows[rows["direction"] != 0].merge(critical.drop(columns="gamma_c"),
                                                on=["_record", "direction"], how="left")
    rows = pd.concat([initial, states], ignore_index=True)
    rows["_back"] = -rows["direction"]  # +1 first, each direction from its initial state
    rows = rows.sort_values(["_record", "_back", "_order"], ignore_index=True)
    samples = pd.DataFrame([_sample_columns(r.metadata, r.kappa, statepoint) for r in records])
    front = samples.iloc[rows["_record"].to_numpy()].reset_index(drop=True)
    front["direction"] = rows["direction"].astype("int64")
    front["gamma_c"] = rows["gamma_c"].astype(float)
    front["K_c"] = rows["K_c"].astype(float)
    rest = rows.drop(columns=["direction", "gamma_c", "K_c", "_record", "_order", "_back"])
    three = front["dim"].to_numpy() == 3
    rest["sigma"] = np.where(three, rest.get("sigma_xz", np.nan), rest.get("sigma_xy", np.nan))
    return pd.concat([front, rest], axis=1)


def tidy_table(record: Record, statepoint: str | None = None) -> pd.DataFrame:
    """A record's rows in the tidy form of :func:`load_records`."""
    return tidy_frame([record], statepoint)


def _statepoint(folder: Path) -> str | None:
    return folder.name if (folder / STATEPOINT_FILE).is_file() else None


def _tidy_arrow(folder: Path, stems: Iterable[str]) -> list[pa.Table]:
    """The tidy rows of the records ``stems`` of ``folder`` as one Arrow table (none if no
    record is readable); a damaged record is left out with a warning naming it."""
    records = []
    for stem in stems:
        try:
            records.append(read_record(folder / f"{stem}.json"))
        except DataFileError as exc:
            warnings.warn(f"left out of the table: {exc}", stacklevel=3)
    if not records:
        return []
    frame = tidy_frame(records, _statepoint(folder))
    return [pa.Table.from_pandas(frame, preserve_index=False)]


def _manifest(catalog: Path) -> set[str] | None:
    """The record tables a catalog holds; None if it is missing or unreadable."""
    try:
        meta = pq.read_schema(catalog).metadata or {}
        return set(json.loads(meta[MANIFEST_KEY]))
    except (OSError, ValueError, KeyError, pa.ArrowException):
        return None


def _updated(folder: Path) -> tuple[pa.Table | None, bool]:
    """(the folder's tidy rows, whether they differ from its catalog); (None, False) when the
    catalog is current or the folder has no records."""
    records = finished_records(folder)
    current = set(records.values())
    held = _manifest(folder / CATALOG)
    if held == current or not records:
        return None, False
    grow = held is not None and held < current
    stems = [s for s, name in records.items() if not grow or name not in held]
    tables = ([pq.read_table(folder / CATALOG)] if grow else []) + _tidy_arrow(folder, stems)
    if not tables:
        return None, False
    table = pa.concat_tables(tables, promote_options="permissive")
    kept = sorted((held if grow else set()) | {records[s] for s in stems})
    return table.replace_schema_metadata({MANIFEST_KEY: json.dumps(kept).encode()}), True


def refresh(folder: str | os.PathLike) -> Path | None:
    """Bring ``folder``'s catalog up to date with its finished records (written atomically);
    its path, or None when the folder has no readable records or cannot be written."""
    folder = Path(folder)
    table, changed = _updated(folder)
    catalog = folder / CATALOG
    if changed:
        try:
            with atomic_path(catalog) as tmp:
                pq.write_table(table, tmp)
        except OSError:
            return None
    return catalog if catalog.is_file() else None


def record_folders(source: str | os.PathLike) -> list[Path]:
    """The folders of records in ``source``: itself if it holds records, and its
    subfolders that do (a study store's statepoints)."""
    root = Path(source)
    if not root.is_dir():
        raise DataFileError(f"{root}: no such folder of records")
    folders = [root] + sorted(Path(e.path) for e in os.scandir(root) if e.is_dir())
    return [f for f in folders if finished_records(f)]


def _conform(table: pa.Table, schema: pa.Schema) -> pa.Table:
    """``table`` with the columns of ``schema``, missing ones null, in its order and types."""
    columns = [table[f.name].cast(f.type) if f.name in table.column_names
               else pa.nulls(len(table), f.type) for f in schema]
    return pa.Table.from_arrays(columns, schema=schema)


def _explicit(paths: list[Path]) -> list[pa.Table]:
    """Tidy rows of records named by their JSON paths."""
    for p in paths:
        if not p.exists():
            raise DataFileError(f"{p}: no such record or folder of records")
        if p.suffix != ".json":
            raise DataFileError(f"{p}: not a record (<stem>.json) nor a folder of records")
    return [t for p in paths for t in _tidy_arrow(p.parent, [p.stem])]


def _sources(source, cache: bool) -> tuple[list[Path], list[pa.Table]]:
    """(catalog files, in-memory tables) holding the records of ``source``."""
    items = [source] if isinstance(source, (str, os.PathLike)) else list(source)
    paths = [Path(p) for p in items]
    files, tables = [], _explicit([p for p in paths if not p.is_dir()])
    for folder in (f for p in paths if p.is_dir() for f in record_folders(p)):
        catalog = refresh(folder) if cache else None
        if catalog is None:
            tables += _tidy_arrow(folder, finished_records(folder))
        else:
            files.append(catalog)
    return files, tables


def load_records(source: str | os.PathLike | Iterable[str | os.PathLike], *,
                 columns: list[str] | None = None, filter: ds.Expression | None = None,
                 cache: bool = True) -> pd.DataFrame:
    """The tidy table (module docstring) of the finished records in ``source``.

    source   a study store, a folder of records (``lmpfiber sample -o``), a record's
             ``<stem>.json``, or a list of these
    columns  the columns to read (default all)
    filter   a ``pyarrow.dataset`` expression selecting rows, e.g.
             ``pyarrow.dataset.field("phase") == "sweep"``
    cache    keep each folder's catalog up to date and read it (False: read every record)

    Rows in no particular order; an empty DataFrame when there is no finished record.
    """
    files, tables = _sources(source, cache)
    schemas = [pq.read_schema(f) for f in files] + [t.schema for t in tables]
    if not schemas:
        return pd.DataFrame()
    schema = pa.unify_schemas(schemas, promote_options="permissive").remove_metadata()
    parts = ([ds.dataset(files, schema=schema, format="parquet")] if files else [])
    parts += [ds.InMemoryDataset([_conform(t, schema) for t in tables], schema=schema)
              ] if tables else []
    absent = sorted(set(columns or ()) - set(schema.names))
    if absent:
        raise ParameterError("columns", f"no column {', '.join(absent)} in the records; they "
                                        f"have {', '.join(schema.names)}")
    try:
        table = ds.dataset(parts).to_table(columns=columns, filter=filter)
    except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError) as exc:
        raise ParameterError("filter", f"cannot select rows with {filter!r}: {exc}") from None
    return table.to_pandas()


#: ``lmpfiber.records.load(STORE)``: the same as :func:`load_records`.
load = load_records
