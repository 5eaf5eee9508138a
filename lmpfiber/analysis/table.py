"""The tidy table of relaxed states that every ensemble analysis reads.

One row per relaxed state of a sample, keyed by (``W``, ``seed``, ``direction``) and, for
bend-stabilized samples, ``kappa``. Strains are dimensionless, stresses and moduli in units
of mu / l0^(d-1) (the paper's mu = l0 = 1). The columns are listed in ``docs/analysis.md``;
extra columns are kept, missing ones only disable the analyses that need them
(:func:`missing`).

Sweeps are compared at equal excess strain Dgamma = direction (gamma - gamma_c) (paper
Sec. III: ensemble averages over samples "with the same distance from their critical
strain"): :func:`curves` bins every curve onto one logarithmic grid of |Dgamma|, signed by
the side of the transition.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DataFileError, ParameterError

#: Columns without which no analysis can run.
REQUIRED = ("W", "seed", "gamma_c")
#: Key of a system: model name, dimension, target connectivity (NaN if undiluted).
SYSTEM_KEYS = ("model", "dim", "z")
#: The paper's model name of triangular networks whose table says ``phantom`` (Sec. II).
PHANTOM = "phantomized triangular"
#: Key of one curve: a sample sheared one way (and, for bending samples, one kappa).
CURVE_KEYS = SYSTEM_KEYS + ("W", "seed", "direction", "kappa")
#: Per-sample columns carried by :func:`samples` when present.
SAMPLE_COLUMNS = ("z_network", "mu", "rho", "n_nodes", "n_bonds", "gamma_c", "K_c")
#: Points per decade of the default excess grid (the sweep of the protocol).
PER_DECADE = 8


Source = str | os.PathLike | pd.DataFrame


def load_table(source: Source | list[Source] | tuple[Source, ...]) -> pd.DataFrame:
    """Read the tidy table from a DataFrame, a Parquet or CSV file, or a study store folder.

    Parameters
    ----------
    source
        A DataFrame (copied), a ``.parquet``/``.csv`` file, or a folder read with
        :func:`lmpfiber.records.load_records`; or a list of them, concatenated (a curve, keyed
        by :data:`CURVE_KEYS`, may come from one source only).

    Returns
    -------
    pandas.DataFrame
        The table with ``W``, ``seed`` and ``direction`` (from the sign of gamma_c where
        absent) as integers, ``kappa`` (0 where absent) as float, the system keys (``model``
        "unknown", ``dim`` 2 and ``z`` NaN where absent; triangular networks with ``phantom``
        true are the model :data:`PHANTOM`), and ``excess`` =
        direction (gamma - gamma_c) where only ``gamma`` is given.
    """
    if isinstance(source, (list, tuple)):
        return _concatenated([load_table(part) for part in source])
    if isinstance(source, pd.DataFrame):
        table = source.copy()
    else:
        table = _read(Path(source))
    if table.empty and not len(table.columns):
        raise DataFileError(f"source: {source} holds no finished record")
    absent = [c for c in REQUIRED if c not in table.columns]
    if absent:
        raise DataFileError(f"source: the table lacks the column(s) {', '.join(absent)} "
                            f"(required: {', '.join(REQUIRED)})")
    if table.empty:
        raise DataFileError("source: the table has no rows")
    table = table.reset_index(drop=True)
    table["W"] = table["W"].astype(int)
    table["seed"] = table["seed"].astype(int)
    table["direction"] = (table["direction"].astype(int) if "direction" in table
                          else np.sign(table["gamma_c"]).astype(int).replace(0, 1))
    table["kappa"] = table["kappa"].fillna(0.0).astype(float) if "kappa" in table else 0.0
    for key, default in zip(SYSTEM_KEYS, ("unknown", 2, np.nan)):
        table[key] = table[key].fillna(default) if key in table else default
    if "phantom" in table:  # a model of its own, from the triangular generator
        phantom = table["phantom"].fillna(False).astype(bool) & table["model"].eq("triangular")
        table.loc[phantom, "model"] = PHANTOM
    table["dim"] = table["dim"].astype(int)
    table["z"] = table["z"].astype(float)
    if "excess" not in table and "gamma" in table:
        table["excess"] = table["direction"] * (table["gamma"] - table["gamma_c"])
    return table


def _concatenated(tables: list[pd.DataFrame]) -> pd.DataFrame:
    if not tables:
        raise DataFileError("source: an empty list of tables")
    keys = pd.concat([t[list(CURVE_KEYS)].drop_duplicates() for t in tables])
    shared = keys.duplicated(keep=False)
    if shared.any():
        first = keys[shared].iloc[0]
        raise DataFileError("source: the same curve is in two of the tables ("
                            + ", ".join(f"{k} = {first[k]}" for k in CURVE_KEYS) + ")")
    return pd.concat(tables, ignore_index=True)


def _read(path: Path) -> pd.DataFrame:
    if path.is_dir():
        try:
            from ..records import load_records
        except ImportError:
            raise DataFileError(f"source: {path} is a folder, and reading a study store needs "
                                "lmpfiber.records.load_records, which this installation "
                                "lacks; pass a .parquet or .csv table") from None
        return load_records(path)
    if not path.is_file():
        raise DataFileError(f"source: no such file or folder: {path}")
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        return pd.read_parquet(path)
    if suffix == ".csv":
        return pd.read_csv(path)
    raise DataFileError(f"source: {path} is neither a folder nor a .parquet/.csv table")


def missing(table: pd.DataFrame, columns: tuple[str, ...] | list[str]) -> list[str]:
    """The names in ``columns`` that ``table`` lacks or holds only as NaN."""
    return [c for c in columns if c not in table.columns or not table[c].notna().any()]


def sweeps(table: pd.DataFrame, *, bending: bool = False) -> pd.DataFrame:
    """Sweep states of central-force samples (``phase == "sweep"``, Dgamma > 0, kappa = 0),
    or with ``bending`` the states of bend-stabilized samples (kappa > 0, both sides)."""
    if "phase" not in table or "excess" not in table:
        return table.iloc[:0]
    if bending:
        keep = (table["kappa"] > 0) & table["phase"].isin(["below", "above", "sweep"])
        keep &= table["excess"] != 0
    else:
        keep = (table["kappa"] == 0) & (table["phase"] == "sweep") & (table["excess"] > 0)
    return table[keep & np.isfinite(table["excess"])]


def samples(table: pd.DataFrame) -> pd.DataFrame:
    """One row per curve (system, W, seed, direction, kappa) with its per-sample columns,
    ``abs_gamma_c`` = |gamma_c|, ``Kc_over_rho`` = K_c / rho and ``psi_c``, the participation
    ratio of the sweep state nearest to gamma_c (the critical state of paper Fig. 3b), when
    present."""
    keep = [c for c in SAMPLE_COLUMNS if c in table.columns]
    out = table.groupby(list(CURVE_KEYS), sort=True, dropna=False)[keep].first().reset_index()
    out["abs_gamma_c"] = out["gamma_c"].abs()
    if "K_c" in out and "rho" in out:
        out["Kc_over_rho"] = out["K_c"] / out["rho"]
    rows = sweeps(table)
    if "psi" in rows and not rows.empty:
        first = rows.sort_values("excess").groupby(list(CURVE_KEYS), sort=True,
                                                   dropna=False)["psi"].first()
        out = out.merge(first.rename("psi_c").reset_index(), on=list(CURVE_KEYS), how="left")
    return out


@dataclass(frozen=True)
class Curves:
    """Curves of one observable on a common grid of signed excess strain.

    Attributes
    ----------
    keys : pandas.DataFrame
        One row per curve: ``W``, ``seed``, ``direction``, ``kappa``.
    excess : numpy.ndarray
        Signed Dgamma of each grid bin, shape (n_bins,), ascending (the geometric mean of the
        binned |Dgamma|).
    values : numpy.ndarray
        Shape (n_curves, n_bins); NaN where a curve has no state in a bin.
    """

    keys: pd.DataFrame
    excess: np.ndarray
    values: np.ndarray

    def take(self, rows: np.ndarray) -> "Curves":
        """The curves at positions ``rows`` (repeats allowed, as in a bootstrap resample)."""
        return Curves(self.keys.iloc[rows].reset_index(drop=True), self.excess,
                      self.values[rows])

    def where(self, mask: np.ndarray) -> "Curves":
        """The curves selected by the boolean ``mask`` over curves."""
        return self.take(np.flatnonzero(mask))


def excess_bins(excess: np.ndarray, per_decade: int = PER_DECADE) -> np.ndarray:
    """Integer bin of each signed Dgamma: sign x round(per_decade log10 |Dgamma|) (offset so
    that the two sides never share a bin)."""
    if per_decade < 1:
        raise ParameterError("per_decade", f"must be an integer >= 1, got {per_decade!r}")
    level = np.rint(per_decade * np.log10(np.abs(excess))).astype(int)
    return np.where(np.asarray(excess) > 0, 10_000 + level, -10_000 - level)


def curves(rows: pd.DataFrame, column: str, *, per_decade: int = PER_DECADE) -> Curves:
    """Bin ``rows[column]`` of every curve onto the excess grid (mean within a bin)."""
    if column not in rows:
        raise ParameterError("column", f"the table has no column {column!r}")
    frame = rows[list(CURVE_KEYS) + ["excess", column]].copy()
    frame = frame[np.isfinite(frame["excess"]) & (frame["excess"] != 0)]
    frame["bin"] = excess_bins(frame["excess"].to_numpy(), per_decade)
    frame["log_x"] = np.log(np.abs(frame["excess"]))
    grid = frame.groupby("bin")["log_x"].mean()
    sign = np.where(grid.index.to_numpy() > 0, 1.0, -1.0)
    wide = frame.groupby(list(CURVE_KEYS) + ["bin"], dropna=False)[column].mean().unstack("bin")
    wide = wide.reindex(columns=grid.index)
    order = np.argsort(sign * np.exp(grid.to_numpy()), kind="stable")
    keys = wide.index.to_frame(index=False)
    return Curves(keys, (sign * np.exp(grid.to_numpy()))[order],
                  wide.to_numpy(dtype=float)[:, order])
