"""The gamma_c search at its edges: the interpolated trial on exact (dyadic) numbers at each
boundary of its rules, the bracket at gamma_max, the largest floppy stress, and the trial
count of an interpolated search on a linear branch."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.models import triangular
from lmpfiber.protocol import Protocol, critical_strain, interpolated_trial

from networks import ThresholdEngine

#: a rigid branch s sigma = (u - 1/2) + THR: it crosses the threshold THR at u* = 1/2 exactly,
#: from any two of its points with dyadic u (the secant's weights are dyadic too)
THR, T = 0.0625, 0.25


def branch(*us: float) -> list[tuple[float, float]]:
    return [(u, u - 0.5 + THR) for u in us]


@pytest.mark.parametrize("lo, hi, points, expected", [
    # lo far below the lower target u* - T/2 = 0.375: the trial goes there
    (0.25, 0.75, branch(0.75, 1.0), 0.375),
    # lo exactly T/4 below the lower target (within reach): close from above, u* + T/2
    (0.3125, 0.75, branch(0.75, 1.0), 0.625),
    # lo past the lower target but u* + T/2 only T/8 above lo: too close, the midpoint
    (0.59375, 0.75, branch(0.75, 1.0), (0.59375 + 0.75) / 2),
    # u* + T/2 exactly T/4 above lo: still too close (strictly inside), the midpoint
    (0.5625, 0.75, branch(0.75, 1.0), (0.5625 + 0.75) / 2),
    # u* + T/2 exactly T/4 below hi: too close to hi, the midpoint
    (0.5, 0.6875, branch(0.6875, 0.9375), (0.5 + 0.6875) / 2),
])
def test_interpolated_trial_boundaries(lo, hi, points, expected):
    assert interpolated_trial(lo, hi, points, THR, T) == expected


def test_interpolated_trial_lower_target_rule():
    """u* - T/2 while lo is more than T/4 below it: at lo = u* - T (T/2 below) still the
    lower target, not the upper."""
    assert interpolated_trial(0.25, 0.75, branch(0.75, 1.0), THR, T) == 0.375
    assert interpolated_trial(0.5 - T, 0.75, branch(0.75, 1.0), THR, T) == 0.375


def test_equal_stresses_fall_back_to_the_secant():
    """Three rigid states whose stresses do not strictly increase: the secant through the two
    nearest (crossing at 1/2), not a division by their equal stresses."""
    pts = branch(0.75, 1.0) + [(1.25, 1.0 - 0.5 + THR)]  # the third repeats the second
    with np.errstate(all="raise"):
        assert interpolated_trial(0.25, 0.75, pts, THR, T) == 0.375


def test_two_rigid_states_of_equal_stress_give_the_midpoint():
    """Two rigid states, the farther no stiffer: no secant (no division by their equal
    stresses), the midpoint."""
    with np.errstate(all="raise"):
        assert interpolated_trial(0.25, 0.75, [(0.75, 0.5), (1.0, 0.5)], THR, T) == 0.5


def test_the_three_nearest_rigid_states_make_the_quadratic():
    """Four rigid states on a cubic u(f): the trial is the quadratic through the three
    nearest the bracket, not the cubic through all four."""
    thr, t = 1e-9, 1e-6
    fs = np.array([1e-3, 2e-3, 4e-3, 8e-3])
    us = 0.1 + 2.0 * fs + 40.0 * fs ** 2 + 3000.0 * fs ** 3
    pts = list(zip(us, fs))
    quadratic = np.polyval(np.polyfit(fs[:3], us[:3], 2), thr)
    cubic = np.polyval(np.polyfit(fs, us, 3), thr)
    assert abs(quadratic - cubic) > 10 * t  # the two differ
    assert interpolated_trial(0.09, us[0], pts, thr, t) == pytest.approx(quadratic - t / 2,
                                                                         abs=1e-12)


@pytest.fixture(scope="module")
def net():
    return triangular(W=6, seed=0, cut=False)


def test_a_rigid_step_at_gamma_max_is_taken(net):
    """gamma_c = 0.27 and gamma_max = 0.3 = 6 dgamma: the sixth step (0.30000000000000004,
    within rounding of gamma_max) is rigid and taken; with gamma_max = 0.29 none is."""
    eng = ThresholdEngine(net, {1: 0.27, -1: 0.27}, {1: 0.1, -1: 0.1})
    r = critical_strain(eng, Protocol(dgamma=0.05, gamma_max=0.3, bisections=4,
                                      excess_min=2e-3, settle=None))
    assert r.gamma_hi <= 0.3 + 1e-12 and r.gamma_lo < 0.27 < r.gamma_hi
    with pytest.raises(ParameterError, match=r"^gamma_max: no rigid state found up to "
                                             r"\|gamma\| = 0.29 \(direction -1\)$"):
        critical_strain(ThresholdEngine(net, {1: 0.27, -1: 0.27}, {1: 0.1, -1: 0.1}),
                        Protocol(dgamma=0.05, gamma_max=0.29, bisections=4, excess_min=2e-3,
                                 settle=None), direction=-1)


@pytest.mark.parametrize("search", ["bisection", "interpolated"])
def test_floppy_sigma_max_is_the_largest_floppy_stress(net, search):
    """Floppy residue 1e-12 (1 - |gamma|): largest at the first bracketing step, 0.05 (the
    floppy bisection trials, at larger strains, carry less)."""
    eng = ThresholdEngine(net, {1: 0.1234, -1: 0.1234}, {1: 0.1, -1: 0.1}, residue=1e-12)
    r = critical_strain(eng, Protocol(dgamma=0.05, bisections=8, excess_min=1e-3,
                                      search=search, settle=None))
    assert r.floppy_sigma_max == pytest.approx(1e-12 * (1 - 0.05), rel=1e-12, abs=0)


@pytest.mark.parametrize("gamma_c", [0.12345, 0.1201])
def test_interpolated_search_on_a_linear_branch_takes_three_trials(net, gamma_c):
    """Bracket [0.12, 0.13] (dgamma 0.01): one rigid state, so the first trial is the
    midpoint 0.125 (rigid); then the secant is exact: u* - t/2 (floppy) and u* + t/2 (rigid)
    close the bracket to the target width. Three trials. With gamma_c = 0.1201 the second
    trial leaves a bracket of 0.0049, within the schedule's width_0 / 2 (not stalled)."""
    eng = ThresholdEngine(net, {1: gamma_c, -1: gamma_c}, {1: 0.05, -1: 0.05})
    p = Protocol(dgamma=0.01, bisections=20, search="interpolated", settle=None)
    r = critical_strain(eng, p)
    assert r.bisections == 3
    assert r.width == pytest.approx(p.target_width, rel=1e-6, abs=0)
    assert r.gamma_lo < gamma_c + 1e-9 / 0.05 <= r.gamma_hi
