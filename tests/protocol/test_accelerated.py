"""The production relaxation (``Minimizer(polish="newton")``) and the settled-rigidity
protocol (``Protocol(settle=...)``) against plain LAMMPS FIRE and converging every trial."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.models import triangular
from lmpfiber.protocol import Protocol, critical_strain

#: Short bisection (bracket 0.01 / 2**10 ~ 1e-5): gamma_c agrees to 1e-6 only when every
#: state is classified the same way by both strategies.
PROTOCOL = Protocol(bisections=10, excess_min=1e-5, settle=None)


@pytest.fixture(scope="module")
def network():
    return triangular(W=12, z=3.3, seed=1)


def _critical(net, minimizer, protocol=PROTOCOL):
    rows = []
    with LammpsShear(net, minimizer=minimizer) as sim:
        result = critical_strain(sim, protocol, on_step=rows.append)
    return result, rows


def test_newton_agrees_with_fire_on_gamma_c_and_sigma(network):
    fire, fire_rows = _critical(network, Minimizer(style="fire", ftol=1e-12, polish=None))
    newton, newton_rows = _critical(network, Minimizer(style="fire", ftol=1e-12, polish="newton"))
    assert 0.15 < fire.gamma_c < 0.25
    assert newton.gamma_c == pytest.approx(fire.gamma_c, rel=1e-6)
    assert [r["gamma"] for r in newton_rows] == [r["gamma"] for r in fire_rows]
    assert [r["rigid"] for r in newton_rows] == [r["rigid"] for r in fire_rows]
    compared = 0
    for a, b in zip(fire_rows, newton_rows):
        assert b["converged"] and b["fnorm"] <= 1e-12
        if abs(a["sigma_xy"]) > 1e-8:
            assert b["sigma_xy"] == pytest.approx(a["sigma_xy"], rel=1e-6)
            compared += 1
        else:
            assert abs(b["sigma_xy"]) < 1e-8
    assert compared >= 3  # the rigid bracketing/bisection states and the two sweep points
    assert any("newton" in r["stop"] for r in newton_rows)


def test_newton_on_ropes_agrees_with_fire_far_past_gamma_c(network, monkeypatch):
    """Far past gamma_c (rms bond strain above 1e-3) the Newton attempts run with the chains of
    2-coordinated nodes as ropes; LAMMPS's re-evaluation of the full network is converged, and
    on the same strain path its stress is plain FIRE's."""
    import lmpfiber.solvers.polish as engine
    reduced = []
    reduce_chains = engine.reduce_chains
    monkeypatch.setattr(engine, "reduce_chains",
                        lambda *a, **k: reduced.append(1) or reduce_chains(*a, **k))
    path = np.arange(0.25, 0.81, 0.05)
    states = {}
    for polish in (None, "newton"):
        with LammpsShear(network, minimizer=Minimizer(ftol=1e-12, polish=polish)) as sim:
            states[polish] = [sim.step_to(g) for g in path]
    assert len(reduced) >= len(path)
    for fire, newton in zip(states[None], states["newton"]):
        assert newton.converged and newton.fnorm <= 1e-12
        assert fire.sigma("xy") > 1e-3
        assert newton.sigma("xy") == pytest.approx(fire.sigma("xy"), rel=1e-8)


def test_settled_rigidity_agrees_with_converged_trials(network):
    fire = Minimizer(style="fire", ftol=1e-12, polish=None)
    full, full_rows = _critical(network, fire)
    fast, fast_rows = _critical(network, fire, dataclasses.replace(PROTOCOL, settle=0.25))
    assert fast.gamma_c == pytest.approx(full.gamma_c, rel=1e-6)
    assert fast.K_c == pytest.approx(full.K_c, rel=1e-3)
    assert [r["rigid"] for r in fast_rows] == [r["rigid"] for r in full_rows]
    settled = [(a, b) for a, b in zip(full_rows, fast_rows) if b["settled"]]
    assert settled and all(a["rigid"] for a, _ in settled)
    for a, b in settled:  # decided at a looser rung: stress within the settle bound
        assert b["fnorm"] > 1e-12 and b["sigma_xy"] == pytest.approx(a["sigma_xy"], rel=0.25)
    for a, b in zip(full_rows, fast_rows):
        assert b["settled"] or b["fnorm"] <= 1e-12
    assert sum(r["iterations"] for r in fast_rows) < sum(r["iterations"] for r in full_rows)


def test_interpolated_search_agrees_with_bisection(network):
    """Same rigidity test, trials placed by interpolation: the brackets overlap (both hold the
    threshold crossing), K_c the same, in fewer trials."""
    minimizer = Minimizer(polish="newton")
    bis, _ = _critical(network, minimizer)
    fast, rows = _critical(network, minimizer, dataclasses.replace(PROTOCOL,
                                                                   search="interpolated"))
    assert fast.width <= PROTOCOL.target_width * (1 + 1e-9)
    assert abs(fast.gamma_c - bis.gamma_c) <= 0.5 * (fast.width + bis.width)
    assert fast.K_c == pytest.approx(bis.K_c, rel=1e-3)
    assert fast.bisections < bis.bisections == PROTOCOL.bisections
    assert sum(r["phase"] == "bisection" for r in rows) == fast.bisections
