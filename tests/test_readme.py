"""The README's Python API example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

from pages import python_block, run_block


def test_python_api_example_runs(tmp_path, monkeypatch, capsys):
    assert len(python_block("README.md", "## Python API").splitlines()) <= 15
    monkeypatch.chdir(tmp_path)
    run_block("README.md", "## Python API")
    lines = capsys.readouterr().out.splitlines()
    assert re.fullmatch(r"gamma_c = 0\.\d{8} \(bracket 9\.5e-09\), K_c = 0\.\d{4}", lines[0])
    path, k_c = lines[1].split()
    assert Path(path).is_file() and float(k_c) > 0
