"""The ladder's rules as pure functions: the style budget, the next rung, its settings."""

from __future__ import annotations

import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.protocol import Protocol
from lmpfiber.solvers.ladder import NewtonLadder, next_rung

#: Short bisection (bracket 0.01 / 2**10 ~ 1e-5): gamma_c agrees to 1e-6 only when every
#: state is classified the same way by both strategies.
PROTOCOL = Protocol(bisections=10, excess_min=1e-5, settle=None)


@pytest.mark.parametrize("fire_drop, newton_drop, noise, expected", [
    (2e-10, 1e-10, 1e-21, 500 * 540 // 20),  # FIRE lowered E more: the budget grows with the cap
    (1e-12, 5e-11, 1e-21, 500),  # W = 100 valley: Newton lowers E, a grown budget goes unused
    (3e-12, 0.0, 1e-21, 500 * 540 // 20),  # Newton made no progress: FIRE gets the grown budget
    (1e-11, 1e-11, 1e-21, 500 * 540 // 20),  # a tie goes to FIRE
    (-2e-12, 3e-12, 4e-11, 500 * 540 // 20),  # E = 11.8: both drops in round-off, FIRE's budget
])
def test_fire_budget_stays_low_only_while_newton_out_descends_fire(fire_drop, newton_drop,
                                                                   noise, expected):
    ladder = NewtonLadder(first_cap=20, style_budget=500)
    assert ladder.budget(540, fire_drop, newton_drop, noise) == expected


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
    assert next_rung(rung, 3.2e-12, fnorm) == pytest.approx(expected, rel=1e-12, abs=0)


@pytest.mark.parametrize("kwargs, name", [({"handover_ftol": 0.0}, "handover_ftol"),
                                          ({"max_cap": 0}, "max_cap"),
                                          ({"max_cap": 2.5}, "max_cap"),
                                          ({"first_cap": 0}, "first_cap"),
                                          ({"first_cap": 1.5}, "first_cap"),
                                          ({"style_budget": 0}, "style_budget"),
                                          ({"gain": 1.0}, "gain")])
def test_bad_ladder_settings(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        NewtonLadder(**kwargs)
