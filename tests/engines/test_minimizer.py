"""Minimizer settings: every check by its message, the defaults, the FIRE timestep and the
force tolerance by value (importable and testable without LAMMPS)."""

from __future__ import annotations

import pytest

from lmpfiber import Box, Network
from lmpfiber.engines.lammps.minimizer import (
    LINE_SEARCHES,
    MIN_STYLES,
    POLISH_STYLES,
    Minimizer,
)
from lmpfiber.errors import ParameterError
from lmpfiber.solvers.ladder import NewtonLadder


def test_defaults_and_choices():
    m = Minimizer()
    assert (m.style, m.ftol, m.etol, m.maxiter, m.maxeval, m.line, m.dt, m.polish) == (
        "fire", None, 0.0, 1_000_000, 10_000_000, "quadratic", None, "fire")
    assert m.ladder == NewtonLadder()
    assert MIN_STYLES == ("fire", "cg", "sd")
    assert POLISH_STYLES == ("fire", "cg", "sd", "newton")
    assert LINE_SEARCHES == ("quadratic", "backtrack", "forcezero")
    for style in MIN_STYLES:
        assert Minimizer(style=style, polish=None).style == style
    assert Minimizer(polish="newton").polish == "newton"


@pytest.mark.parametrize("kwargs, message", [
    ({"style": "lbfgs"}, r"^style: unknown minimizer 'lbfgs'; choose from \('fire', 'cg', 'sd'\)"),
    ({"polish": "bfgs"}, r"^polish: unknown polish 'bfgs'; choose from .*'newton'\) or None"),
    ({"line": "exact"}, r"^line: unknown line search 'exact'"),
    ({"ftol": 0.0}, r"^ftol: must be in \(0, inf\), got 0.0"),
    ({"ftol": -1e-12}, r"^ftol: must be in \(0, inf\)"),
    ({"etol": -0.1}, r"^etol: must be in \[0, 1\), got -0.1"),
    ({"etol": 1.0}, r"^etol: must be in \[0, 1\), got 1.0"),
    ({"maxiter": 0}, r"^maxiter: must be in \[1, inf\), got 0"),
    ({"maxeval": 0}, r"^maxeval: must be in \[1, inf\), got 0"),
    ({"ladder": {"first_cap": 5}}, r"^ladder: must be a NewtonLadder"),
    ({"dt": 0.0}, r"^dt: must be in \(0, inf\), got 0.0"),
])
def test_bad_settings_name_the_parameter(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Minimizer(**kwargs)


def test_edge_values_are_accepted():
    assert Minimizer(etol=0.5, maxiter=1, maxeval=1, ftol=1e-300, dt=1e-9).maxiter == 1


def test_fire_timestep():
    """0.05 sqrt(l0_min / mu) unless dt is given."""
    assert Minimizer().timestep(0.25, 1.0) == pytest.approx(0.025, rel=1e-15)
    assert Minimizer().timestep(1.0, 4.0) == pytest.approx(0.025, rel=1e-15)
    assert Minimizer(dt=0.3).timestep(0.25, 1.0) == 0.3


def test_tolerance_is_ftol_or_the_network_default():
    net = Network([[0.0, 0.0], [1.0, 0.0]], Box((4.0, 4.0)), [[0, 1]], [1.0])
    assert Minimizer().tolerance(net) == 1e-12
    assert Minimizer(ftol=3e-11).tolerance(net) == 3e-11
    assert isinstance(Minimizer(ftol=1).tolerance(net), float)
