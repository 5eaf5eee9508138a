"""The LAMMPS shear driver: analytic modulus, flips, save/restore, flags and errors."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.engines.lammps.driver import parse_minimize_log
from lmpfiber.errors import LammpsError, ParameterError
from lmpfiber.protocol.quasistatic import strain_grid, sweep

G_TRIANGULAR = np.sqrt(3) / 4  # linear shear modulus of the full lattice, units mu / l0


@pytest.mark.parametrize("mu", [1.0, 2.0])
def test_full_lattice_linear_shear_modulus(full_lattice, mu):
    with LammpsShear(full_lattice, mu=mu) as sim:
        sim.relax()
        step = sim.step_to(1e-6)
    assert step.converged
    assert step.sigma("xy") / 1e-6 == pytest.approx(G_TRIANGULAR * mu, rel=1e-6)
    # affine: energy = V G gamma^2 / 2
    area = np.prod(full_lattice.box.lengths)
    assert step.energy == pytest.approx(0.5 * area * G_TRIANGULAR * mu * 1e-12, rel=1e-5)


def test_floppy_then_rigid_and_flags(diluted12):
    with LammpsShear(diluted12) as sim:
        table = sweep(sim, strain_grid(0.4, 0.05))
    assert table["converged"].all()
    assert (table["stop"] == "force tolerance").all()
    floppy = table[table["gamma"] <= 0.15]
    rigid = table[table["gamma"] >= 0.3]
    assert np.abs(floppy["sigma_xy"]).max() < 1e-11  # default ftol keeps floppy residue tiny
    assert (rigid["sigma_xy"] > 1e-4).all()
    assert (np.diff(rigid["sigma_xy"]) > 0).all()
    assert (table["iterations"][1:] > 0).all()


def test_box_flip_keeps_stress(diluted12):
    """Tilt beyond Lx/2 is flipped by one period: same lattice, so sigma(gamma) is smooth."""
    lx, ly = diluted12.box.lengths
    flip = 0.5 * lx / ly  # strain where the tilt reaches Lx/2 (0.577 for W = 12)
    h = 1e-3
    with LammpsShear(diluted12) as sim:
        for g in strain_grid(flip - 0.05, 0.05):
            sim.step_to(g)
        s1, s2 = (sim.step_to(flip - k * h).sigma("xy") for k in (3, 1))
        assert 0 < sim.lammps_tilt() < 0.5 * lx
        s3 = sim.step_to(flip + h).sigma("xy")
        assert -0.5 * lx < sim.lammps_tilt() < 0  # flipped by one period
        assert sim.strain_of_box() == pytest.approx(flip + h - lx / ly, rel=1e-12)
        back = sim.step_to(flip - h).sigma("xy")
    # linear extrapolation across the flip holds to the curvature error, and the path reverses
    assert s3 == pytest.approx(2 * s2 - s1, abs=1e-2 * abs(s2 - s1))
    assert back == pytest.approx(s2, rel=1e-7)


def test_manual_flip_by_one_period_same_stress(diluted12):
    lx = diluted12.box.lengths[0]
    with LammpsShear(diluted12) as sim:
        sim.step_to(0.3)
        ref = sim.relax()
        state = sim.save_state()
        sim.restore_state(type(state)(state.gamma, state.tilt - lx, state.positions))
        flipped = sim.relax()
    assert flipped.sigma("xy") == pytest.approx(ref.sigma("xy"), rel=1e-10)
    assert flipped.energy == pytest.approx(ref.energy, rel=1e-10)


def test_save_restore_round_trip(diluted12):
    with LammpsShear(diluted12) as sim:
        sim.step_to(0.25)
        state = sim.save_state()
        first = sim.step_to(0.3)
        sim.step_to(0.5)
        sim.restore_state(state)
        assert sim.gamma == 0.25
        np.testing.assert_allclose(sim.positions(), state.positions, atol=1e-12)
        again = sim.step_to(0.3)
    assert again.sigma("xy") == pytest.approx(first.sigma("xy"), rel=1e-9)


def test_unconverged_step_is_flagged(diluted12):
    with LammpsShear(diluted12, minimizer=Minimizer(maxiter=5, polish=None)) as sim:
        step = sim.step_to(0.3)
    assert not step.converged
    assert step.stop == "max iterations"
    assert step.iterations == 5


def test_cg_polish_reaches_ftol(diluted12):
    with LammpsShear(diluted12, minimizer=Minimizer(style="cg")) as sim:
        steps = [sim.step_to(g) for g in strain_grid(0.4, 0.05)]
    assert all(s.converged and s.fnorm <= 1e-12 for s in steps)


def test_lammps_errors_are_wrapped(diluted12):
    with LammpsShear(diluted12) as sim:
        sim._set(min_style="nosuchstyle")  # a deck variable LAMMPS rejects
        with pytest.raises(LammpsError, match="relax.lmp"):
            sim.relax()


def test_comm_cutoff_must_hold_every_bond(diluted12):
    with pytest.raises(ParameterError, match="^comm_cutoff:"):
        LammpsShear(diluted12, comm_cutoff=0.2)


@pytest.mark.parametrize("kwargs, name", [({"ftol": -1.0}, "ftol"), ({"style": "hftn"}, "style"),
                                          ({"maxiter": 0}, "maxiter"), ({"dt": 0.0}, "dt")])
def test_minimizer_validation(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        Minimizer(**kwargs)


def test_default_tolerance_follows_the_force_floor(diluted12):
    """ftol None: 1e-12 while 4 x the round-off floor is below it (W = 12), else 4 x the floor
    (triangular W = 100: floor 8.1e-13); an explicit ftol is used as given."""
    from lmpfiber.models import triangular
    from lmpfiber.physics.conventions import default_ftol, force_floor
    big = triangular(W=100, z=3.3, seed=1)
    assert Minimizer().tolerance(diluted12) == default_ftol(diluted12) == 1e-12
    assert Minimizer().tolerance(big) == pytest.approx(4 * force_floor(big), rel=1e-12, abs=0)
    assert 3e-12 < Minimizer().tolerance(big) < 3.5e-12
    assert Minimizer(ftol=1e-10).tolerance(big) == 1e-10
    assert Minimizer().tolerance(big, mu=2.0) == pytest.approx(8 * force_floor(big), rel=1e-12,
                                                                   abs=0)


def test_parse_minimize_log():
    text = """  Stopping criterion = force tolerance
  Energy initial, next-to-last, final =
    0.1 0.2 0.3
  Iterations, force evaluations = 595 603
  Force two-norm initial, final = 0.0025 9.5e-13
  Force max component initial, final = 0.001 2.7e-13
"""
    assert parse_minimize_log(text) == {"stop": "force tolerance", "iterations": 595,
                                        "evaluations": 603, "fnorm": 9.5e-13, "fmax": 2.7e-13}
    with pytest.raises(LammpsError):
        parse_minimize_log("nothing here")
