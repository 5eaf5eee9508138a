"""Every network model through the protocol command line: generate, critical, sample; the
sample's record against the critical command's result on the same network."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lmpfiber.cli import main
from lmpfiber.protocol import Protocol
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


@pytest.fixture(scope="module")
def critical_runs(tmp_path_factory):
    """``lmpfiber critical`` (positive shear) of each model's network, run once: its JSON (K_c
    from the same two sweep points as the sample's)."""
    found = {}

    def run(name: str, capsys) -> dict:
        if name not in found:
            data = tmp_path_factory.mktemp(name) / "net.data"
            dim = ["--dim", "3"] if "--dim" in MODELS[name] else []
            assert main(["generate", *MODELS[name], "--seed", "1", "-o", str(data)]) == 0
            capsys.readouterr()
            assert main(["critical", str(data), *dim, *FAST, *SWEEP]) == 0
            found[name] = json.loads(capsys.readouterr().out)
        return found[name]
    return run


@pytest.mark.parametrize("name", sorted(MODELS))
def test_critical_on_every_model(name, critical_runs, capsys):
    out = critical_runs(name, capsys)
    assert 0 < out["gamma_lo"] < out["gamma_c"] < out["gamma_hi"] < 2.0
    assert out["width"] == pytest.approx(0.05 / 2 ** 10)
    assert out["K_c"] > 1e-3  # a finite jump of K at gamma_c


@pytest.mark.parametrize("name", sorted(MODELS))
def test_sample_on_every_model(name, critical_runs, tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["sample", *MODELS[name], "--seed", "1", *FAST, *SWEEP, "-q", "-o", str(out)]) == 0
    (path,) = out.glob("*.json")
    rec = read_record(path)
    for d in ("+1", "-1"):
        c = rec.metadata["critical"][d]
        assert 0 < abs(c["gamma_c"]) < 2.0 and c["K_c"] > 1e-3
    assert rec.table["converged"].all()
    # the positive direction is the critical command's run on the same network, exactly
    alone = critical_runs(name, capsys)
    plus, minus = rec.metadata["critical"]["+1"], rec.metadata["critical"]["-1"]
    for key in ("gamma_c", "gamma_lo", "gamma_hi", "width"):
        assert plus[key] == alone[key]
    assert plus["K_c"] == pytest.approx(alone["K_c"], rel=1e-9)
    assert minus["gamma_c"] < 0 and rec.metadata["K_c_mean"] == pytest.approx(
        (plus["K_c"] + minus["K_c"]) / 2, rel=1e-15)
    # the sweeps: the protocol's excess strains from each gamma_c, rigid, loaded in their
    # direction's sense, K_c the modulus of the first two points
    comp = "sigma_xz" if rec.metadata["network"]["dim"] == 3 else "sigma_xy"
    excess = Protocol(excess_min=1e-4, excess_max=1e-1, per_decade=1).excess_strains()
    for d, c in ((1, plus), (-1, minus)):
        sweep = rec.table[(rec.table["direction"] == d) & (rec.table["phase"] == "sweep")]
        np.testing.assert_allclose(sweep["excess"], excess, rtol=1e-12)
        np.testing.assert_allclose(sweep["gamma"], c["gamma_c"] + d * sweep["excess"],
                                   rtol=1e-12)
        assert sweep["rigid"].all() and (d * sweep[comp] > 0).all()
        assert sweep["K"].iloc[0] == c["K_c"]
    assert rec.metadata["network"]["seed"] == 1 and rec.metadata["network"]["W"] == int(
        MODELS[name][2])
