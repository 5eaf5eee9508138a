"""The accelerated relaxation (``Minimizer(polish="newton")``) against plain LAMMPS FIRE, and
the settled-rigidity protocol (``Protocol(settle=...)``) against converging every trial."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.models import triangular
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.protocol import Protocol, critical_strain
from lmpfiber.physics.energy import stress

#: Short bisection (bracket 0.01 / 2**10 ~ 1e-5): gamma_c agrees to 1e-6 only when every
#: state is classified the same way by both strategies.
PROTOCOL = Protocol(bisections=10, excess_min=1e-5)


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


@pytest.mark.parametrize("polish", [None, "newton"])
def test_loosened_relaxation_restores_ftol(network, polish):
    with LammpsShear(network, minimizer=Minimizer(polish=polish)) as sim:
        sim.relax()
        loose = sim.step_to(0.3, 1e5)
        assert loose.converged and 1e-12 < loose.fnorm <= 1e-7
        tight = sim.relax()
        assert tight.converged and tight.fnorm <= 1e-12
        with pytest.raises(ParameterError, match="^loosen:"):
            sim.relax(0.1)
        assert sim.relax().fnorm <= 1e-12


def test_newton_ladder_escalates(network):
    """Each failed Newton attempt triples the next one's iteration cap (up to newton_maxiter);
    FIRE's budget after it is newton_after, or newton_after x cap / newton_first
    (:func:`_fire_budget`); the first FIRE run has none. (Once an attempt has stalled, a FIRE
    run that reaches its rung within newton_after goes on to the next rung instead.)"""
    def relaxed(**kwargs):
        with LammpsShear(network, minimizer=Minimizer(polish="newton", **kwargs)) as sim:
            sim.relax()
            return sim.step_to(0.3)

    step = relaxed(newton_ftol=1e-5, newton_first=1, newton_maxiter=9)
    caps = [int(n) for n in re.findall(r"newton \((\d+) it\)", step.stop)]
    assert step.converged and step.fnorm <= 1e-12
    assert caps[:2] == [1, 3] and max(caps) <= 9 and len(caps) >= 3
    step = relaxed(newton_ftol=1e-4, newton_first=1, newton_maxiter=9, newton_after=30)
    runs = step.stop.split("; ")
    fire = [run for run in runs if run.startswith("fire")]
    assert step.converged and runs[0] == "fire to 0.0001: force tolerance"  # unbudgeted
    cut = [k for k, run in enumerate(fire) if run.endswith("max iterations")]
    assert len(cut) >= 2 and cut[:2] == [1, 2]  # the runs after the first attempts
    newton = sum(int(k) for k in re.findall(r"newton \((\d+) it\)", step.stop))
    assert step.iterations > 30 * len(cut) + newton  # each cut run spent at least 30


def test_newton_ladder_leaves_a_fast_fire_alone(network):
    """Once a Newton attempt lowered the energy by less than _NEWTON_GAIN of it, a FIRE run
    that reaches its rung in fewer than newton_after iterations goes on to the next rung
    without another attempt; while the attempts gain more (from far above the minimum),
    every rung FIRE reaches gets one; with newton_after = 1 no FIRE run is fast."""
    def runs(newton_ftol, newton_after):
        with LammpsShear(network, minimizer=Minimizer(
                polish="newton", newton_ftol=newton_ftol, newton_first=1, newton_maxiter=9,
                newton_after=newton_after)) as sim:
            sim.relax()
            step = sim.step_to(0.3)
        assert step.converged and step.fnorm <= 1e-12
        return step.stop.split("; ")

    def attempts(stop):
        return [k for k, run in enumerate(stop) if run.startswith("newton")]

    near = runs(1e-5, 10 ** 6)
    assert near[0] == "fire to 1e-05: force tolerance" and attempts(near) == [1]
    assert len(near) > 3 and all(r.endswith("force tolerance") for r in near[2:])
    far = runs(1e-2, 10 ** 6)
    assert attempts(far)[:2] == [1, 3] and len(far) > attempts(far)[-1] + 2
    assert all(r.startswith("fire") for r in far[attempts(far)[-1] + 1:])
    assert len(attempts(runs(1e-5, 1))) >= 3


def test_newton_attempts_may_stall_only_after_a_fast_fire_run(network, monkeypatch):
    """The ladder passes ``stall`` (_NEWTON_GAIN) to a Newton attempt exactly when the FIRE
    run before it reached its rung in fewer than newton_after iterations: with newton_after
    = 10^6 every FIRE run that reached its rung is fast, with newton_after = 1 none is."""
    from lmpfiber.engines.lammps.driver import _NEWTON_GAIN
    import lmpfiber.solvers.polish as engine
    polish, seen = engine.polish_bonds, []

    def recording(*args, stall=None, **kwargs):
        seen.append(stall)
        return polish(*args, stall=stall, **kwargs)

    monkeypatch.setattr(engine, "polish_bonds", recording)
    for after in (10 ** 6, 1):
        seen.clear()
        with LammpsShear(network, minimizer=Minimizer(
                polish="newton", newton_ftol=1e-2, newton_first=1, newton_maxiter=9,
                newton_after=after)) as sim:
            sim.relax()
            seen.clear()
            step = sim.step_to(0.3)
        runs = step.stop.split("; ")
        before = [runs[k - 1] for k, run in enumerate(runs) if run.startswith("newton")]
        assert step.converged and len(seen) == len(before) >= 2
        fast = [after > 1 and not run.endswith("max iterations") for run in before]
        assert seen == [_NEWTON_GAIN if f else None for f in fast]
        assert any(fast) == (after > 1)


@pytest.mark.parametrize("fire_drop, newton_drop, noise, expected", [
    (2e-10, 1e-10, 1e-21, 500 * 540 // 20),  # FIRE lowered E more: the budget grows with the cap
    (1e-12, 5e-11, 1e-21, 500),  # W = 100 valley: Newton lowers E, a grown budget goes unused
    (3e-12, 0.0, 1e-21, 500 * 540 // 20),  # Newton made no progress: FIRE gets the grown budget
    (1e-11, 1e-11, 1e-21, 500 * 540 // 20),  # a tie goes to FIRE
    (-2e-12, 3e-12, 4e-11, 500 * 540 // 20),  # E = 11.8: both drops in round-off, FIRE's budget
])
def test_fire_budget_stays_low_only_while_newton_out_descends_fire(fire_drop, newton_drop,
                                                                   noise, expected):
    from lmpfiber.engines.lammps.driver import _fire_budget
    assert _fire_budget(500, 540, 20, fire_drop, newton_drop, noise) == expected


def test_newton_ladder_budgets_every_rung(network):
    """FIRE first reaches newton_ftol without a budget (Newton started far from a minimum can
    jump into another basin: W = 50 seed 1, -0.31125, a rigid state with sigma -3.8e-6 where
    FIRE and the old ladder relax to a floppy one); after the first Newton attempt FIRE is
    cut by its budget at the intermediate rungs too, and a rung tightens only once FIRE or
    Newton reached it."""
    with LammpsShear(network, minimizer=Minimizer(polish="newton", newton_ftol=1e-4,
                                                  newton_first=1, newton_maxiter=3,
                                                  newton_after=2)) as sim:
        sim.relax()
        step = sim.step_to(0.3)
    runs = step.stop.split("; ")
    fire = [(float(r.split()[2].rstrip(":")), r.endswith("max iterations"))
            for r in runs if r.startswith("fire")]
    newton = [r for r in runs if r.startswith("newton")]
    assert step.converged and step.fnorm <= 1e-12
    assert runs[0] == "fire to 0.0001: force tolerance"
    assert any(cut for rung, cut in fire if rung > 1e-12)  # a budget at an intermediate rung
    assert any(a == b > 1e-12 for (a, cut), (b, _) in zip(fire, fire[1:]) if cut)  # rung kept
    for (rung, cut), (after, _) in zip(fire, fire[1:]):  # kept, or tightened by decades
        decades = np.log10(rung / after)
        assert (cut and after == rung) or after == pytest.approx(1e-12) or (
            decades > 0.99 and decades == pytest.approx(round(decades)))
    assert len(newton) == len(fire) - 1 or len(newton) == len(fire)


@pytest.mark.parametrize("rung, fnorm, expected", [
    (1e-7, 5e-8, 1e-8),     # one decade: the state does not meet the next rung
    (1e-7, 7.4e-9, 1e-9),   # past 1e-8, which the state already meets
    (1e-8, 7.0e-12, 3.2e-12),  # past every rung: exactly ftol
    (1e-10, 2e-9, 1e-11),   # reached by style and left above by Newton: one decade
    (3.3e-12, 1e-13, 3.2e-12),  # within 1 % of ftol: ftol
])
def test_next_rung_skips_the_rungs_already_met(rung, fnorm, expected):
    """Once a rung is reached the ladder tightens it past every rung the state meets, so that
    style has work to do before the next, longer Newton attempt."""
    from lmpfiber.engines.lammps.driver import _next_rung
    assert _next_rung(rung, 3.2e-12, fnorm) == pytest.approx(expected, rel=1e-12)


def test_newton_result_is_lammps_own_evaluation(network):
    with LammpsShear(network, minimizer=Minimizer(polish="newton", newton_ftol=1e-6)) as sim:
        sim.relax()
        step = sim.step_to(0.3)
        e, sigma, forces = sim.evaluate()
        x, box = sim.positions(), sim.box
    assert step.converged and step.fnorm <= 1e-12 and "newton" in step.stop
    assert np.linalg.norm(forces) <= 1e-12
    assert step.energy == pytest.approx(e, rel=1e-12)
    assert step.sigma("xy") > 1e-4
    ref = stress(x, box, network.bonds, network.rest_lengths, 1.0)
    np.testing.assert_allclose(step.stress, ref, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(step.stress, sigma, rtol=1e-12, atol=1e-15)


def test_newton_refuses_bending(network):
    with pytest.raises(ParameterError, match="polish"):
        LammpsShear(network, minimizer=Minimizer(polish="newton"), kappa=0.1)


@pytest.mark.parametrize("kwargs, name", [({"polish": "lm"}, "polish"),
                                          ({"newton_ftol": 0.0}, "newton_ftol"),
                                          ({"newton_maxiter": 0}, "newton_maxiter"),
                                          ({"newton_maxiter": 2.5}, "newton_maxiter"),
                                          ({"newton_first": 0}, "newton_first"),
                                          ({"newton_first": 1.5}, "newton_first")])
def test_bad_newton_settings(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        Minimizer(**kwargs)
