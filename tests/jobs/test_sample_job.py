"""SampleJob without running it: checks by message, record names, presets and the network
(an existing record and a leftover journal: test_record_settings.py)."""

from __future__ import annotations

import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.jobs import SampleJob
from lmpfiber.models import generate
from lmpfiber.protocol import preset


@pytest.mark.parametrize("kwargs, message", [
    ({"model": "hexagonal", "params": {"W": 8, "seed": 1}}, "^model: unknown"),
    ({"model": "triangular", "params": {"seed": 1}},
     "^W: a sample needs the generator keyword 'W'"),
    ({"model": "triangular", "params": {"W": 8}}, "^seed: a sample needs the generator keyword"),
    ({"model": "triangular", "params": {"W": 8, "seed": 1}, "kappa": -1e-5},
     r"^kappa: must be in \[0, inf\)"),
    ({"model": "triangular", "params": {"W": 8, "seed": 1}, "mu": 0.0},
     r"^mu: must be in \(0, inf\), got 0.0"),
    ({"model": "triangular", "params": {"W": 8, "seed": 1}, "mu": float("inf")},
     r"^mu: must be in \(0, inf\)"),
])
def test_bad_jobs_name_the_parameter(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        SampleJob(**kwargs)


@pytest.mark.parametrize("model, params, kappa, stem", [
    ("triangular", {"W": 20, "z": 3.3, "seed": 3}, 0.0, "triangular_W20_z3.3_seed3"),
    ("triangular", {"W": 20, "seed": 3}, 0.0, "triangular_W20_zfull_seed3"),
    ("triangular", {"W": 20, "z": 3.3, "seed": 3, "phantom": True}, 0.0,
     "triangular_W20_z3.3_seed3_phantomTrue"),
    ("mikado", {"W": 12, "z": 3.0, "seed": 1}, 1e-5, "mikado_W12_z3_seed1_kappa1e-05"),
    ("packing", {"W": 5, "seed": 2, "dim": 3}, 0.0, "packing_W5_zfull_seed2_dim3"),
])
def test_stem_names_the_sample(model, params, kappa, stem):
    job = SampleJob(model, params, kappa=kappa)
    assert job.stem == stem
    assert job.params["z"] == params.get("z")  # z defaults to None (undiluted)


def test_defaults_are_the_paper_preset():
    job = SampleJob("triangular", {"W": 8, "seed": 1})
    paper = preset("paper")
    assert (job.protocol, job.minimizer) == (paper.protocol, paper.minimizer)
    assert (job.kappa, job.mu, job.directions) == (0.0, 1.0, (1, -1))
    fast = SampleJob.from_preset("triangular", preset_name="fast", W=8, seed=1, kappa=2e-5,
                                 mu=2.0)
    assert (fast.protocol, fast.minimizer) == (preset("fast").protocol, preset("fast").minimizer)
    assert (fast.kappa, fast.mu, fast.params) == (2e-5, 2.0, {"z": None, "W": 8, "seed": 1})


def test_network_is_the_generator_network():
    job = SampleJob("voronoi", {"W": 8, "z": 2.6, "seed": 4})
    assert job.network() == generate("voronoi", W=8, z=2.6, seed=4)
