"""The FIRE -> Newton ladder run by the LAMMPS engine: escalation, budgets, stalls, re-evaluation."""

from __future__ import annotations

import re

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.errors import ParameterError
from lmpfiber.models import triangular
from lmpfiber.physics.energy import stress
from lmpfiber.protocol import Protocol
from lmpfiber.solvers.ladder import NewtonLadder

#: Short bisection (bracket 0.01 / 2**10 ~ 1e-5): gamma_c agrees to 1e-6 only when every
#: state is classified the same way by both strategies.
PROTOCOL = Protocol(bisections=10, excess_min=1e-5, settle=None)


@pytest.fixture(scope="module")
def network():
    return triangular(W=12, z=3.3, seed=1)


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
    (:meth:`NewtonLadder.budget`); the first FIRE run has none. (Once an attempt has stalled, a FIRE
    run that reaches its rung within newton_after goes on to the next rung instead.)"""
    def relaxed(**kwargs):
        with LammpsShear(network, minimizer=Minimizer(polish="newton",
                                                      ladder=NewtonLadder(**kwargs))) as sim:
            sim.relax()
            return sim.step_to(0.3)

    step = relaxed(handover_ftol=1e-5, first_cap=1, max_cap=9)
    caps = [int(n) for n in re.findall(r"newton \((\d+) it\)", step.stop)]
    assert step.converged and step.fnorm <= 1e-12
    assert caps[:2] == [1, 3] and max(caps) <= 9 and len(caps) >= 3
    step = relaxed(handover_ftol=1e-4, first_cap=1, max_cap=9, style_budget=30)
    runs = step.stop.split("; ")
    fire = [run for run in runs if run.startswith("fire")]
    assert step.converged and runs[0] == "fire to 0.0001: force tolerance"  # unbudgeted
    cut = [k for k, run in enumerate(fire) if run.endswith("max iterations")]
    assert len(cut) >= 2 and cut[:2] == [1, 2]  # the runs after the first attempts
    newton = sum(int(k) for k in re.findall(r"newton \((\d+) it\)", step.stop))
    assert step.iterations > 30 * len(cut) + newton  # each cut run spent at least 30


def test_newton_ladder_leaves_a_fast_fire_alone(network):
    """Once a Newton attempt lowered the energy by less than the ladder's gain of it, a FIRE run
    that reaches its rung in fewer than newton_after iterations goes on to the next rung
    without another attempt; while the attempts gain more (from far above the minimum),
    every rung FIRE reaches gets one; with newton_after = 1 no FIRE run is fast."""
    def runs(newton_ftol, newton_after):
        with LammpsShear(network, minimizer=Minimizer(polish="newton", ladder=NewtonLadder(
                handover_ftol=newton_ftol, first_cap=1, max_cap=9,
                style_budget=newton_after))) as sim:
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
    """The ladder passes ``stall`` (the ladder's gain) to a Newton attempt exactly when the FIRE
    run before it reached its rung in fewer than newton_after iterations: with newton_after
    = 10^6 every FIRE run that reached its rung is fast, with newton_after = 1 none is."""
    import lmpfiber.engines.lammps.driver as engine
    polish, seen = engine.polish_bonds, []

    def recording(*args, stall=None, **kwargs):
        seen.append(stall)
        return polish(*args, stall=stall, **kwargs)

    monkeypatch.setattr(engine, "polish_bonds", recording)
    for after in (10 ** 6, 1):
        seen.clear()
        with LammpsShear(network, minimizer=Minimizer(polish="newton", ladder=NewtonLadder(
                handover_ftol=1e-2, first_cap=1, max_cap=9, style_budget=after))) as sim:
            sim.relax()
            seen.clear()
            step = sim.step_to(0.3)
        runs = step.stop.split("; ")
        before = [runs[k - 1] for k, run in enumerate(runs) if run.startswith("newton")]
        assert step.converged and len(seen) == len(before) >= 2
        fast = [after > 1 and not run.endswith("max iterations") for run in before]
        assert seen == [NewtonLadder().gain if f else None for f in fast]
        assert any(fast) == (after > 1)


def test_newton_ladder_budgets_every_rung(network):
    """FIRE first reaches newton_ftol without a budget (Newton started far from a minimum can
    jump into another basin: W = 50 seed 1, -0.31125, a rigid state with sigma -3.8e-6 where
    FIRE and the old ladder relax to a floppy one); after the first Newton attempt FIRE is
    cut by its budget at the intermediate rungs too, and a rung tightens only once FIRE or
    Newton reached it."""
    with LammpsShear(network, minimizer=Minimizer(polish="newton", ladder=NewtonLadder(
            handover_ftol=1e-4, first_cap=1, max_cap=3, style_budget=2))) as sim:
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


def test_newton_result_is_lammps_own_evaluation(network):
    with LammpsShear(network, minimizer=Minimizer(
            polish="newton", ladder=NewtonLadder(handover_ftol=1e-6))) as sim:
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
                                          ({"ladder": "newton"}, "ladder")])
def test_bad_minimizer_settings(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        Minimizer(**kwargs)
