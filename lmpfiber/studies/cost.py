"""The cost model of a study: CPU seconds per sample as a power law of the number of sites
N = W^dim, fitted on measured samples, and the wall time of a study on N workers.

The cost of a sample is the CPU time of its relaxations, resumed ones included (the record's
``cpu_time.total``), and of its network's generation (``provenance.generate_cpu_seconds``).
For each (model, dim, preset, bending) the model fits log cost = log a + b log N by least
squares (:func:`scipy.stats.linregress`) on the store's own finished records when they span
two sizes or more, else on those and the calibration table shipped with lmpfiber
(``calibration.csv``, written by ``lmpfiber study calibrate``). A group measured at one size
only takes the exponent of the pooled fit over its preset (every model and dimension) and its
own prefactor; a group not measured at all takes the pooled fit. The dimension of a
statepoint is its ``dim`` option (the packing model's), else 2. The wall time is that of
longest-first list scheduling of the predicted costs on N workers.
"""

from __future__ import annotations

import heapq
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import DataFileError
from ..io.atomic import atomic_path
from ..records import finished_records
from .statepoint import Statepoint
from .store import Store

#: The calibration table shipped with lmpfiber (``lmpfiber study calibrate``).
CALIBRATION = Path(__file__).with_name("calibration.csv")
#: Columns of a calibration table, one row per measured sample.
COLUMNS = ("model", "preset", "bending", "W", "seed", "dim", "n_nodes", "cpu_seconds", "host",
           "load", "code")


def sample_cost(meta: dict) -> float:
    """CPU seconds of a record: its relaxations (``cpu_time.total``) and its generation."""
    cpu = meta["cpu_time"]
    total = cpu["total"] if isinstance(cpu, dict) else cpu
    generated = meta.get("provenance", {}).get("generate_cpu_seconds", 0.0)
    return math.nan if total is None else float(total) + float(generated or 0.0)


def measured_samples(store: Store) -> pd.DataFrame:
    """One row (:data:`COLUMNS`) per finished record of ``store`` (``load``: the host's load
    average when the sample ended, NaN for records without it)."""
    rows = []
    for sp_id in store.statepoint_ids():
        sp, folder = store.statepoint(sp_id), store.folder(sp_id)
        for stem in finished_records(folder):
            meta = json.loads((folder / f"{stem}.json").read_text())
            net = meta["network"]
            where = meta.get("provenance", {})
            rows.append({"model": sp.model, "preset": sp.preset, "bending": sp.kappa > 0,
                         "W": sp.W, "seed": net["seed"], "dim": net["dim"],
                         "n_nodes": net["n_nodes"], "cpu_seconds": sample_cost(meta),
                         "host": where.get("host", ""),
                         "load": where.get("load_average", math.nan),
                         "code": meta["versions"]["lmpfiber_code"]})
    return pd.DataFrame(rows, columns=list(COLUMNS))


def read_calibration(path: str | Path = CALIBRATION) -> pd.DataFrame:
    """A calibration table (:data:`COLUMNS`); empty if ``path`` does not exist."""
    path = Path(path)
    if not path.is_file():
        return pd.DataFrame(columns=list(COLUMNS))
    table = pd.read_csv(path)
    if set(COLUMNS) - set(table.columns):
        raise DataFileError(f"{path}: a calibration table needs the columns {', '.join(COLUMNS)}")
    return table


def write_calibration(stores: Iterable[Store], path: str | Path) -> pd.DataFrame:
    """The measured samples of ``stores`` as the calibration table ``path`` (atomically)."""
    table = pd.concat([measured_samples(s) for s in stores], ignore_index=True)
    table = table.sort_values(["model", "preset", "bending", "W", "seed"], ignore_index=True)
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    return table


@dataclass(frozen=True)
class PowerLaw:
    """cost = prefactor x N^exponent (CPU s), N = W^dim; ``exponent_err`` its standard
    error, ``n`` samples at ``sizes`` distinct N, ``source``: ``store``, ``calibration`` or
    ``pooled``."""

    prefactor: float
    exponent: float
    exponent_err: float
    n: int
    sizes: int
    source: str

    def __call__(self, N: float) -> float:
        return self.prefactor * float(N) ** self.exponent


def sites(rows: pd.DataFrame) -> np.ndarray:
    """N = W^dim of each row."""
    return rows["W"].to_numpy(float) ** rows["dim"].to_numpy(float)


def fit_power_law(N: np.ndarray, cost: np.ndarray, source: str) -> PowerLaw | None:
    """The least-squares power law of ``cost`` against ``N`` in log-log (None with fewer
    than two distinct N)."""
    N, cost = np.asarray(N, float), np.asarray(cost, float)
    keep = np.isfinite(cost) & (cost > 0)
    N, cost = N[keep], cost[keep]
    if len(np.unique(N)) < 2:
        return None
    fit = stats.linregress(np.log(N), np.log(cost))
    return PowerLaw(float(np.exp(fit.intercept)), float(fit.slope), float(fit.stderr),
                    len(N), len(np.unique(N)), source)


def dimension(sp: Statepoint) -> int:
    """The dimension of a statepoint's networks: its ``dim`` option, else 2."""
    return int(sp.options.get("dim", 2))


class CostModel:
    """Power laws per (model, dim, preset, bending) from a store's samples and a calibration
    table (module docstring)."""

    def __init__(self, store_rows: pd.DataFrame, calibration: pd.DataFrame):
        self.store_rows, self.calibration = store_rows, calibration
        self._laws: dict[tuple, PowerLaw | None] = {}

    @classmethod
    def for_store(cls, store: Store | None, calibration: str | Path = CALIBRATION
                  ) -> "CostModel":
        rows = measured_samples(store) if store is not None else pd.DataFrame(
            columns=list(COLUMNS))
        return cls(rows, read_calibration(calibration))

    @staticmethod
    def _group(rows: pd.DataFrame, key: tuple) -> pd.DataFrame:
        """The rows of (model, dim, preset, bending); model and dim None: every one."""
        model, dim, preset, bending = key
        keep = (rows["preset"] == preset) & (rows["bending"].astype(bool) == bending)
        if model is not None:
            keep &= (rows["model"] == model) & (rows["dim"].astype(int) == dim)
        return rows[keep]

    def law(self, model: str, dim: int, preset: str, bending: bool) -> PowerLaw | None:
        """The power law of one group (module docstring); None if nothing is measured."""
        key = (model, int(dim), preset, bool(bending))
        if key not in self._laws:
            self._laws[key] = self._fit(key)
        return self._laws[key]

    def _fit(self, key: tuple) -> PowerLaw | None:
        own = self._group(self.store_rows, key)
        both = pd.concat([own, self._group(self.calibration, key)])
        for rows, source in ((own, "store"), (both, "calibration")):
            law = fit_power_law(sites(rows), rows["cpu_seconds"], source)
            if law is not None:
                return law
        every = self._group(pd.concat([self.store_rows, self.calibration]),
                            (None, None) + key[2:])
        pooled = fit_power_law(sites(every), every["cpu_seconds"], "pooled")
        if pooled is None or both.empty:
            return pooled
        logs = np.log(both["cpu_seconds"].to_numpy(float)) - pooled.exponent * np.log(
            sites(both))
        return PowerLaw(float(np.exp(np.mean(logs))), pooled.exponent, pooled.exponent_err,
                        len(both), 1, "pooled")

    def predict(self, sp: Statepoint) -> float:
        """Predicted CPU seconds of one sample of ``sp`` (NaN when nothing is measured)."""
        dim = dimension(sp)
        law = self.law(sp.model, dim, sp.preset, sp.kappa > 0)
        return math.nan if law is None else law(float(sp.W) ** dim)


def makespan(costs: Iterable[float], workers: int) -> float:
    """Wall time of running ``costs`` longest first, each on the first free of ``workers``."""
    loads = [0.0] * max(1, int(workers))
    for cost in sorted(costs, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + cost)
    return max(loads)
