"""Every network model through the protocol command line: generate, critical, sample."""

from __future__ import annotations

import json

import pytest

from lmpfiber.cli import main
from lmpfiber.records import read_record

FAST = ["--dgamma", "0.05", "--bisections", "10", "--excess-min", "1e-4"]
SWEEP = ["--excess-max", "1e-1", "--per-decade", "1"]

#: A small instance of each model at the paper's z (Voronoi: 2.6), seed 1.
MODELS = {
    "mikado": ["mikado", "--W", "12", "--z", "3.3"],
    "voronoi": ["voronoi", "--W", "8", "--z", "2.6"],
    "packing-2d": ["packing", "--W", "8", "--z", "3.3"],
    "packing-3d": ["packing", "--W", "5", "--z", "3.3", "--dim", "3"],
    "phantom": ["triangular", "--W", "16", "--z", "3.3", "--phantom"],
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_critical_on_every_model(name, tmp_path, capsys):
    data = tmp_path / "net.data"
    dim = ["--dim", "3"] if "--dim" in MODELS[name] else []
    assert main(["generate", *MODELS[name], "--seed", "1", "-o", str(data)]) == 0
    capsys.readouterr()
    assert main(["critical", str(data), *dim, *FAST]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0 < out["gamma_lo"] < out["gamma_c"] < out["gamma_hi"] < 2.0
    assert out["width"] == pytest.approx(0.05 / 2 ** 10)
    assert out["K_c"] > 1e-3  # a finite jump of K at gamma_c


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MODELS))
def test_sample_on_every_model(name, tmp_path):
    out = tmp_path / "runs"
    assert main(["sample", *MODELS[name], "--seed", "1", *FAST, *SWEEP, "-q", "-o", str(out)]) == 0
    (path,) = out.glob("*.json")
    rec = read_record(path)
    for d in ("+1", "-1"):
        c = rec.metadata["critical"][d]
        assert 0 < abs(c["gamma_c"]) < 2.0 and c["K_c"] > 1e-3
    assert rec.table["converged"].all()
