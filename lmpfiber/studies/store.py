"""The study store: one folder per statepoint, one record per seed.

::

    STORE/
      store.json                     format, lmpfiber version that created it
      studies/<name>.<sha8>.json     every study run into the store: its statepoints and
                                     seeds, and the study file's text
      <statepoint id>/
        statepoint.json              the statepoint (its id is the folder name) and its
                                     resolved protocol and minimizer settings
        <stem>.json                  a finished record (lmpfiber.records: metadata ...)
        <stem>.<sha16>.parquet       ... and its table
        <stem>.journal               the journal of a sample being run, or killed
        <stem>.lock                  the claim of the process running it (lmpfiber.studies.claims)
        <stem>.failed.json           the failed attempts of a sample: type, message, traceback
        catalog.parquet              the tidy rows of the folder's records (lmpfiber.records)

Every file is written atomically (:mod:`lmpfiber.io.atomic`). A statepoint folder made with
other resolved settings than the current preset gives (a code change of a preset) is refused,
so that one statepoint never mixes records of two protocols.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import DataFileError, ParameterError
from ..io.atomic import write_text_atomic
from ..records import finished_records
from ..records.catalog import STATEPOINT_FILE
from .claims import STALE_AFTER, is_stale, read_owner
from .spec import Study
from .statepoint import Statepoint

STORE_FILE = "store.json"
STORE_FORMAT = 1


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DataFileError(f"{path}: not a readable study store file ({exc})") from None


def _complete(stored: Any, current: Any) -> Any:
    """``stored`` with the entries it lacks taken from ``current`` (a field added to a
    settings class after the store was made compares equal if its default is kept)."""
    if not (isinstance(stored, dict) and isinstance(current, dict)):
        return stored
    return {k: _complete(stored[k], current.get(k)) if k in stored else v
            for k, v in current.items()} | {k: v for k, v in stored.items() if k not in current}


def _differences(stored: dict, current: dict, prefix: str = "") -> list[str]:
    out = []
    for k in sorted(set(stored) | set(current)):
        a, b = stored.get(k), current.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k}: {a!r} in the store, {b!r} now")
    return out


@dataclass(frozen=True)
class SampleState:
    """What the store holds of one sample: ``done`` (a finished record), ``failure`` (the
    last failed attempt, a dict, or None), ``running`` (``host:pid`` of a live claim's
    owner, or None)."""

    seed: int
    stem: str
    done: bool
    failure: dict | None
    running: str | None


class Store:
    """The study store at ``root`` (module docstring)."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def folder(self, sp: Statepoint | str) -> Path:
        return self.root / (sp if isinstance(sp, str) else sp.id)

    def check(self) -> None:
        """Refuse a folder that is not a store (:class:`DataFileError`)."""
        if not (self.root / STORE_FILE).is_file():
            raise DataFileError(f"{self.root}: not a study store (no {STORE_FILE}; "
                                "lmpfiber study run makes one)")
        _json(self.root / STORE_FILE)

    def prepare(self, study: Study) -> None:
        """Make the store (if new), keep a copy of the study file and write or check every
        statepoint's ``statepoint.json``."""
        if self.root.exists() and any(self.root.iterdir()) and not (
                self.root / STORE_FILE).is_file():
            raise ParameterError("store", f"{self.root} is a folder with files but not a "
                                          "study store; give a new or empty folder")
        self.root.mkdir(parents=True, exist_ok=True)
        if not (self.root / STORE_FILE).is_file():
            write_text_atomic(self.root / STORE_FILE, json.dumps(
                {"format": STORE_FORMAT, "lmpfiber": __version__}, indent=1) + "\n")
        entry = {"name": study.name, "description": study.description,
                 "samples": [{"statepoint": sp.as_dict(), "seeds": list(seeds)}
                             for sp, seeds in study.samples], "text": study.text}
        text = json.dumps(entry, indent=1) + "\n"
        copy = self.root / "studies" / (
            f"{study.name}.{hashlib.sha256(text.encode()).hexdigest()[:8]}.json")
        if not copy.is_file():
            copy.parent.mkdir(exist_ok=True)
            write_text_atomic(copy, text)
        for sp in study.statepoints:
            self._statepoint_file(sp)

    def _statepoint_file(self, sp: Statepoint) -> None:
        folder = self.folder(sp)
        path = folder / STATEPOINT_FILE
        entry = {"id": sp.id, "statepoint": sp.as_dict(), "settings": sp.settings()}
        if not path.is_file():
            folder.mkdir(exist_ok=True)
            write_text_atomic(path, json.dumps(entry, indent=1) + "\n")
            return
        stored = _json(path)
        found = _complete(stored.get("settings"), entry["settings"])
        if found != entry["settings"]:
            lines = _differences(found, entry["settings"])
            raise ParameterError("preset", f"statepoint {sp.id} ({sp.label}) in {self.root} "
                                 f"was run with other settings: {'; '.join(lines[:4])}. Pin "
                                 "the stored values in the study file's [protocol] / "
                                 "[minimizer] tables, or use a new store")

    def statepoint_ids(self) -> list[str]:
        """The statepoint folders of the store, sorted."""
        if not self.root.is_dir():
            return []
        return sorted(e.name for e in os.scandir(self.root)
                      if e.is_dir() and (Path(e.path) / STATEPOINT_FILE).is_file())

    def statepoint(self, sp_id: str) -> Statepoint:
        """The statepoint of folder ``sp_id``."""
        return Statepoint.from_dict(_json(self.folder(sp_id) / STATEPOINT_FILE)["statepoint"])

    def studies(self) -> list[Study]:
        """The studies run into the store, as they were expanded when run."""
        out = []
        for path in sorted((self.root / "studies").glob("*.json")):
            entry = _json(path)
            samples = tuple((Statepoint.from_dict(e["statepoint"]), tuple(e["seeds"]))
                            for e in entry["samples"])
            out.append(Study(entry["name"], entry["description"], samples, entry["text"]))
        return out

    def expected(self) -> dict[str, tuple[Statepoint, list[int]]]:
        """Every statepoint of the store's studies (and folders) with the seeds asked for."""
        out = {i: (self.statepoint(i), []) for i in self.statepoint_ids()}
        for study in self.studies():
            for sp, seeds in study.samples:
                known = out.setdefault(sp.id, (sp, []))[1]
                known += [s for s in seeds if s not in known]
        return out

    def samples(self, sp: Statepoint, seeds: list[int],
                stale_after: float = STALE_AFTER) -> list[SampleState]:
        """The state of each sample ``seeds`` of ``sp``."""
        folder = self.folder(sp)
        done = finished_records(folder) if folder.is_dir() else {}
        out = []
        for seed in seeds:
            stem = sp.job(seed).stem
            failed = folder / f"{stem}.failed.json"
            failure = _json(failed)["attempts"][-1] if failed.is_file() else None
            found = read_owner(folder / f"{stem}.lock")
            running = None
            if found is not None and not is_stale(found[0], found[2], stale_after):
                running = "unknown" if found[0] is None else f"{found[0].host}:{found[0].pid}"
            out.append(SampleState(seed, stem, stem in done, failure, running))
        return out
