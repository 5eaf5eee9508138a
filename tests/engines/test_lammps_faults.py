"""Numerical faults of the LAMMPS engine become typed errors carrying the strain and the
minimizer's state: a relaxation that cannot converge, a NaN position (a bond stretched past
comm_cutoff: test_comm_cutoff.py); a closed engine says so."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, LammpsState, Minimizer
from lmpfiber.engines.lammps.decks import lammps_failure
from lmpfiber.errors import (ConvergenceError, LammpsError, LostAtomsError, NonFiniteError,
                             ParameterError, SimulationError)
from lmpfiber.models import triangular
from lmpfiber.protocol import Protocol, critical_strain


@pytest.fixture(scope="module")
def net():
    return triangular(W=8, z=3.3, seed=1)


def test_a_relaxation_that_cannot_converge_names_gamma_and_the_minimizer_state(net):
    tiny = Minimizer(maxiter=1, polish=None)
    with LammpsShear(net, minimizer=tiny) as sim:
        with pytest.raises(ConvergenceError, match=r"gamma = 0.01 \(bracketing\) not conv") as e:
            critical_strain(sim, Protocol(retries=0, settle=None))
    err = e.value
    assert err.gamma == pytest.approx(0.01) and err.minimizer is tiny
    assert err.step.iterations == 1 and not err.step.converged and err.step.fnorm > sim.ftol


def _broken(sim: LammpsShear, change) -> LammpsState:
    state = sim.save_state()
    x = state.positions.copy()
    change(x, sim)
    return LammpsState(state.gamma, state.tilt, x)


def test_a_nan_position_is_a_non_finite_error_at_its_strain(net):
    with LammpsShear(net) as sim:
        sim.step_to(0.02)
        sim.restore_state(_broken(sim, lambda x, s: x.__setitem__((3, 0), np.nan)))
        with pytest.raises(NonFiniteError) as e:
            sim.relax()
    assert e.value.gamma == pytest.approx(0.02)
    assert isinstance(e.value, SimulationError) and e.value.minimizer is sim.minimizer


@pytest.mark.parametrize("message, kind", [
    ("ERROR: Lost atoms: original 91 current 90", LostAtomsError),
    ("ERROR on proc 0: Bond atoms 3 4 missing at step 7", LammpsError),
    ("ERROR: Bond atoms missing at step 7\nFor more information see ...", LostAtomsError),
    ("ERROR on proc 0: Non-numeric atom coords - simulation unstable", NonFiniteError),
    ("ERROR: Unknown command: foo", LammpsError)])
def test_lammps_messages_map_to_typed_errors_on_one_line(message, kind):
    err = lammps_failure(message)
    assert type(err) is kind and "\n" not in str(err)


def test_a_closed_engine_says_so(net):
    sim = LammpsShear(net)
    sim.close()
    sim.close()  # idempotent
    for call in (sim.relax, lambda: sim.step_to(0.01), sim.positions, sim.save_state):
        with pytest.raises(ParameterError, match="^engine: this LammpsShear is closed"):
            call()
