"""Protocol(search="fold"): gamma_c as the fold of the floppy branch, against the bisection."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import ParameterError
from lmpfiber.models import triangular
from lmpfiber.protocol import Protocol, critical_strain, preset, run_sample
from lmpfiber.protocol.fold_search import placed_state

from networks import chain_stress, zigzag_chain

CHAIN = Protocol(dgamma=0.05, excess_min=1e-5, excess_max=1e-1, per_decade=2, settle=None,
                 search="fold")


def test_chain_fold_is_exact_and_the_sweep_starts_from_it():
    net = zigzag_chain()
    gc, kc = 0.6, 0.6 ** 2 / (net.box.lengths[0] * (1 + 0.6 ** 2) ** 1.5)
    with LammpsShear(net) as sim:
        run = run_sample(sim, CHAIN)
    t = run.table
    for d in (1, -1):
        c = run.critical[d]
        assert c.search == "fold" and c.bisections == 0 and c.width == 0
        assert c.gamma_c == pytest.approx(d * gc, abs=1e-9)
        assert c.K_c == pytest.approx(kc, rel=1e-4)
        assert c.fold["K_fold"] == pytest.approx(kc, rel=1e-8) and c.fold["stable"]
        assert c.fold["gamma_threshold"] == pytest.approx(d * (gc + 1e-9 / kc), abs=1e-9)
        fold_row = t[(t["direction"] == d) & (t["phase"] == "fold")]
        assert len(fold_row) == 1 and fold_row["energy"].iloc[0] < 1e-20
        assert not fold_row["rigid"].iloc[0] and fold_row["cpu_seconds"].iloc[0] > 0
        sweep = t[(t["direction"] == d) & (t["phase"] == "sweep")]
        np.testing.assert_allclose(sweep["sigma_xy"], chain_stress(sweep["gamma"].to_numpy(), net),
                                   rtol=1e-6)
        assert set(c.cpu_seconds) == {"bracketing", "bisection", "sweep", "fold"}


def test_fold_lies_in_the_bisection_bracket_on_a_diluted_lattice():
    net = triangular(W=8, z=3.3, seed=2)
    p = preset("paper")
    with LammpsShear(net, minimizer=p.minimizer) as sim:
        bisection = critical_strain(sim, p.protocol)
    with LammpsShear(net, minimizer=p.minimizer) as sim:
        fold = critical_strain(sim, dataclasses.replace(p.protocol, search="fold"))
    assert bisection.search == "bisection" and bisection.fold is None
    assert bisection.gamma_lo <= fold.fold["gamma_threshold"] <= bisection.gamma_hi
    assert fold.gamma_c < bisection.gamma_lo  # the fold is below the threshold's bias
    assert fold.K_c == pytest.approx(bisection.K_c, rel=1e-4)
    assert fold.fold["K_fold"] == pytest.approx(bisection.K_c, rel=1e-3)


def test_fold_search_with_the_reference_engine_and_placed_states():
    net = zigzag_chain()
    engine = ReferenceShear(net)
    c = critical_strain(engine, CHAIN)
    assert c.gamma_c == pytest.approx(0.6, abs=1e-9)
    state = placed_state(engine, net.positions + 0.25, 0.3)
    assert state.gamma == 0.3 and np.all(np.isfinite(state.positions))
    with LammpsShear(net) as sim:
        placed = placed_state(sim, net.positions, 0.7)
        assert placed.gamma == 0.7 and abs(placed.tilt) <= 0.5 * net.box.lengths[0]


def test_fold_search_refuses_bending():
    with pytest.raises(ParameterError, match="central-force"):
        critical_strain(ReferenceShear(triangular(W=6, z=3.3, seed=1), kappa=1e-3), CHAIN)


def test_a_fold_search_that_does_not_converge_falls_back_to_the_bisection(monkeypatch):
    import lmpfiber.protocol.fold_search as fold_search
    from lmpfiber.errors import ConvergenceError

    def fails(*args, **kwargs):
        raise ConvergenceError("Newton on the fold system did not converge")

    monkeypatch.setattr(fold_search, "find_fold", fails)
    net = zigzag_chain()
    with LammpsShear(net) as sim:
        c = critical_strain(sim, CHAIN)
    assert c.search == "bisection" and "did not converge" in c.fold["error"]
    assert c.bisections == CHAIN.bisections and c.gamma_c == pytest.approx(0.6, abs=1e-7)
