"""benchmarks/validation.py (the README's ensemble, run for real by test_validation_slow.py)
on one tiny seed: its stored row and its table, so that a broken script shows in the
default suite."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).parents[2] / "benchmarks" / "validation.py"


@pytest.fixture(scope="module")
def validation():
    spec = importlib.util.spec_from_file_location("validation_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_one_seed_row_and_table(validation, tmp_path):
    row = validation.one(6, 1, None, tmp_path)
    assert (row["W"], row["seed"], row["settle"]) == (6, 1, None)
    assert isinstance(row["cpu_seconds"], float) and row["cpu_seconds"] > 0
    assert 0 < row["gamma_c"] < 2 and row["K_c"] > 0 and row["direction"] == 1
    (tmp_path / "W6_seed1.json").write_text(json.dumps(row))
    table = validation.table(6, tmp_path).splitlines()
    assert len(table) == 3 and table[2].startswith("| 1 | None | ")
    assert f"{row['gamma_c']:.9f}" in table[2] and f"{row['K_c'] / row['rho']:.5f}" in table[2]
