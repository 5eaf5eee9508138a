"""Small study files for the tests: W = 8-10 triangular networks with a short protocol (6
bisections, a sweep of 7 points), about a second of CPU per sample."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

#: Protocol overrides of the fast preset that keep a W = 8 sample near one CPU second.
TINY = {"bisections": 6, "excess_min": 1e-3, "per_decade": 2}
#: Record-table columns that differ between two runs of one sample (timings).
TIMINGS = ["seconds", "cpu_seconds"]


def study_text(name: str, models: list[dict], seeds, protocol: dict | None = None) -> str:
    """A study file's TOML: the fast preset with :data:`TINY` (or ``protocol``) overrides."""
    def value(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, bool):
            return str(v).lower()
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        return str(list(v)) if isinstance(v, (list, tuple)) else repr(v)
    lines = [f'name = "{name}"', 'preset = "fast"', f"seeds = {value(seeds)}", "[protocol]"]
    lines += [f"{k} = {value(v)}" for k, v in (TINY if protocol is None else protocol).items()]
    for block in models:
        lines += ["[[models]]"] + [f"{k} = {value(v)}" for k, v in block.items()]
    return "\n".join(lines) + "\n"


def write_study(folder: Path, name: str, models: list[dict], seeds,
                protocol: dict | None = None) -> Path:
    """The study file ``folder/<name>.toml`` of :func:`study_text`."""
    path = Path(folder) / f"{name}.toml"
    path.write_text(study_text(name, models, seeds, protocol))
    return path


def same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Two record tables are equal in every value but their timings, exactly."""
    pd.testing.assert_frame_equal(a.drop(columns=TIMINGS), b.drop(columns=TIMINGS),
                                  check_exact=True)
