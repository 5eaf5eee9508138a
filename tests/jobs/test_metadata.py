"""The record metadata of a sample, from a run whose answer is known: an engine with
different gamma_c and K_c in the two directions (no minimizer involved, tests/networks.py)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

from lmpfiber.jobs.metadata import sample_metadata
from lmpfiber.models import triangular
from lmpfiber.protocol import PHASES, Protocol, run_sample

from networks import ThresholdEngine

GAMMA_C = {1: 0.11, -1: 0.23}  # |gamma_c| of each direction
K_C = {1: 0.4, -1: 0.1}


@pytest.fixture(scope="module")
def sample():
    net = triangular(W=6, seed=0, cut=False)
    protocol = Protocol(bisections=12, excess_min=1e-3, excess_max=1e-1, per_decade=1,
                        settle=None)
    run = run_sample(ThresholdEngine(net, GAMMA_C, K_C), protocol)
    model = {"model": "triangular", "W": 6, "seed": 0, "z": None, "cut": False}
    meta = sample_metadata(run, network=net, model=model, protocol=protocol,
                           engine={"name": "analytic", "mu": 1.0})
    return net, protocol, run, meta


def test_directions_are_labelled_by_their_sign(sample):
    _, protocol, run, meta = sample
    assert set(meta["critical"]) == {"+1", "-1"}
    width = protocol.dgamma / 2 ** protocol.bisections
    for label, d in (("+1", 1), ("-1", -1)):
        c = meta["critical"][label]
        assert c["direction"] == d
        assert c["gamma_c"] == pytest.approx(d * GAMMA_C[d], abs=width)
        assert c["K_c"] == pytest.approx(K_C[d], rel=1e-6)  # sigma linear above gamma_c
        assert c == run.critical[d].as_dict()
    assert meta["K_c_mean"] == pytest.approx((K_C[1] + K_C[-1]) / 2, rel=1e-6)
    assert set(meta["force_histogram_at_gamma_c"]) == {"+1", "-1"}
    for label, d in (("+1", 1), ("-1", -1)):
        edges, density = run.histograms[d]
        entry = meta["force_histogram_at_gamma_c"][label]
        assert entry["edges"] is edges and entry["density"] is density


def test_network_protocol_and_engine_entries(sample):
    net, protocol, _, meta = sample
    network = dict(meta["network"])
    # 108 unit bonds over the area 6 x 3 sqrt(3): 2 sqrt(3) per unit area
    assert network.pop("length_density") == pytest.approx(2 * np.sqrt(3), rel=1e-14, abs=0)
    assert network == {"model": "triangular", "W": 6, "seed": 0, "z": None, "cut": False,
                       "n_nodes": 36, "n_bonds": 108, "z_network": 6.0, "z_crosslinks": 6.0,
                       "dim": 2, "box": list(net.box.lengths)}
    assert meta["protocol"] == asdict(protocol)
    assert meta["engine"] == {"name": "analytic", "mu": 1.0}
    assert set(meta["versions"]) >= {"lmpfiber", "lmpfiber_code", "python", "numpy", "pandas",
                                     "scipy", "qdldl"}


def test_times_add_up_per_phase(sample):
    _, _, run, meta = sample
    table = run.table
    for key, column in (("wall_time", "seconds"), ("cpu_time", "cpu_seconds")):
        times = meta[key]
        assert set(times) == {"total", *PHASES}
        assert times["total"] == getattr(run, column)
        for phase in PHASES:
            assert times[phase] == pytest.approx(table.loc[table["phase"] == phase,
                                                           column].sum(), rel=1e-12, abs=1e-15)
        assert sum(times[p] for p in PHASES) <= times["total"] + 1e-12
