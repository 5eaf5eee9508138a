"""The protocol: bisection logic (analytic engine), K_c scheme (synthetic sigma), an exactly
solvable chain, and gamma_c of LAMMPS against the scipy reference through the same code."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pandas as pd
import pytest

from lmpfiber.engines.base import StepResult
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import (ConvergenceError, DataFileError, LostAtomsError,
                             MinimumImageError, MixedCodeWarning, ParameterError)
from lmpfiber.models import triangular
from lmpfiber.physics.conventions import force_floor
from lmpfiber.physics.network import Box, Network
from lmpfiber.physics.shear import differential_modulus, strained_box
from lmpfiber.records import read_journal, write_journal
from lmpfiber.protocol import (
    Protocol,
    critical_modulus,
    critical_strain,
    interpolated_trial,
    run_bending_sample,
    run_sample,
)

from networks import chain_stress, zigzag_chain


class Analytic:
    """Engine with sigma_xy = s K_c (|gamma| - gamma_c)+ (s = sign gamma), affine positions.

    ``unconverged[k]`` = number of runs that stop short of convergence at the k-th step_to.
    ``residue``: minimizer residue, sigma_xy += residue x loosen (the tolerance factor);
    ``stuck``: a residue that stays the same at every loosened tolerance and is gone at the
    full one (a minimizer creeping in a flat landscape); fnorm = 1e-12 x loosen, or
    ``stalled`` for a run that stops short of convergence, whose stress is off by +1e-6.
    Records (from, to) of every step_to and the strain of every restore_state.
    """

    mu, kappa = 1.0, 0.0

    def __init__(self, network: Network, gamma_c: float, K_c: float, unconverged=None,
                 residue: float = 0.0, stuck: float = 0.0, stalled: float = 1e-11,
                 power: float = 1.0):
        self.network, self.gc, self.kc, self.residue = network, gamma_c, K_c, residue
        self.stuck, self.stalled, self.power = stuck, stalled, power
        self.unconverged = dict(unconverged or {})
        self._gamma, self.steps, self.restored, self._left = 0.0, [], [], 0
        self.loosens: list[float] = []

    @property
    def gamma(self) -> float:
        return self._gamma

    @property
    def box(self):
        return strained_box(self.network.box, self._gamma)

    def _result(self, loosen: float) -> StepResult:
        self._left -= 1
        s = (1 if self._gamma >= 0 else -1) * self.kc * max(abs(self._gamma) - self.gc,
                                                             0.0) ** self.power
        s += self.residue * loosen + (self.stuck if loosen > 1 else 0.0)
        converged = self._left < 0
        f = 1e-12 * loosen if converged else self.stalled
        s += 0.0 if converged else 1e-6
        return StepResult(self._gamma, 0.5 * s * s, (0.0, 0.0, 0.0, s, 0.0, 0.0), 7, 8,
                          f, f, "exact", converged)

    def relax(self, loosen: float = 1.0) -> StepResult:
        self.loosens.append(loosen)
        return self._result(loosen)

    def step_to(self, gamma: float, loosen: float = 1.0) -> StepResult:
        self.steps.append((self._gamma, gamma))
        self.loosens.append(loosen)
        self._gamma = gamma
        self._left = self.unconverged.get(len(self.steps), 0)
        return self._result(loosen)

    def positions(self) -> np.ndarray:
        x = np.array(self.network.positions)
        x[:, 0] += self._gamma * x[:, 1]
        return x

    def save_state(self):
        return ("state", self._gamma)

    def restore_state(self, state) -> None:
        self.restored.append(state[1])
        self._gamma = state[1]


@pytest.fixture(scope="module")
def small():
    return triangular(W=6, seed=0, cut=False)


@pytest.mark.parametrize("direction", [1, -1])
def test_bisection_restarts_from_last_floppy_state(small, direction):
    gc, kc, p = 0.123456789, 0.05, Protocol(dgamma=0.01, bisections=20, settle=None)
    eng = Analytic(small, gc, kc)
    r = critical_strain(eng, p, direction=direction)
    true = direction * (gc + p.threshold / kc)  # where |sigma| reaches the threshold
    assert r.width == pytest.approx(0.01 / 2 ** 20, rel=1e-9)
    assert abs(r.gamma_lo) < abs(true) <= abs(r.gamma_hi)
    assert r.gamma_c == pytest.approx(0.5 * (r.gamma_lo + r.gamma_hi), abs=1e-15)
    assert r.K_c == pytest.approx(kc, rel=1e-8)
    assert r.minimizations == 13 + 20 and r.iterations == 7 * 33
    # every bisection step starts from the largest floppy strain seen so far
    floppy = 0.12 * direction
    for start, target in eng.steps[13:33]:
        assert start == floppy
        if abs(target) < abs(true):
            floppy = target
    assert floppy == r.gamma_lo and eng.restored[-1] == r.gamma_lo
    # the K_c sweep starts from the last floppy state, at gamma_c +- 1e-6
    assert eng.steps[33] == (r.gamma_lo, pytest.approx(r.gamma_c + direction * 1e-6))


def test_interpolated_trial_placement():
    t, thr = 1e-8, 1e-9
    rigid = [(0.3, 2e-3 + thr), (0.2, 1e-3 + thr)]  # slope 0.01: threshold crossed at 0.1
    assert interpolated_trial(0.0, 0.2, rigid, thr, t) == pytest.approx(0.1 - t / 2, abs=1e-15)
    # lo already at the lower target: the trial closes the bracket from above
    assert interpolated_trial(0.1 - 0.4 * t, 0.2, rigid, thr, t) == pytest.approx(0.1 + t / 2,
                                                                                 abs=1e-15)
    # three states: inverse quadratic, exact for u quadratic in sigma (sigma = sqrt(u - 0.1))
    curved = [(0.1 + x, np.sqrt(x) + thr) for x in (0.01, 0.04, 0.09, 0.16)]
    assert interpolated_trial(0.0, 0.11, curved, thr, t) == pytest.approx(0.1 - t / 2,
                                                                          abs=1e-12)
    # not increasing over three: the secant through the two nearest (crossing at 0.1)
    kinked = [(0.2, 1e-3 + thr), (0.3, 2e-3 + thr), (0.4, 1e-3)]
    assert interpolated_trial(0.0, 0.2, kinked, thr, t) == pytest.approx(0.1 - t / 2,
                                                                         abs=1e-15)
    for lo, hi, pts, stalled in [(0.0, 0.2, rigid[:1], False),  # one rigid state: midpoint
                                 (0.0, 0.2, rigid, True),  # two trials did not halve it
                                 (0.0, 0.2, [(0.3, 1e-3), (0.2, 2e-3)], False),  # decreasing
                                 (0.1 + t, 0.2, rigid, False)]:  # crossing below lo
        assert interpolated_trial(lo, hi, pts, thr, t, stalled) == 0.5 * (lo + hi)


@pytest.mark.parametrize("power, most, gc, kc", [
    (1.0, 4, 0.123456789, 0.05), (0.5, 8, 0.123456789, 0.05), (1.2, 16, 0.123456789, 0.05),
    (2.0, 16, 0.123456789, 0.05),
    # infinite slope at gamma_c: the predictions fall short, the halving schedule takes over
    (0.8, 40, 0.123456789, 0.05), (0.9317, 40, 0.10037991254774097, 0.3246178562096431)])
@pytest.mark.parametrize("direction", [1, -1])
def test_interpolated_search_reaches_the_bisection_width(small, direction, power, most, gc, kc):
    """sigma = K (gamma - gamma_c)^power: linear (the paper's K_c jump), concave, convex;
    never wider than bisection's bracket, in at most 2 x bisections trials."""
    bis = critical_strain(Analytic(small, gc, kc, power=power), Protocol(bisections=20, settle=None),
                          direction=direction)
    eng = Analytic(small, gc, kc, power=power)
    r = critical_strain(eng, Protocol(bisections=20, search="interpolated", settle=None),
                        direction=direction)
    true = direction * (gc + (1e-9 / kc) ** (1 / power))
    assert abs(r.gamma_lo) < abs(true) <= abs(r.gamma_hi)
    assert r.width <= 0.01 / 2 ** 20 * (1 + 1e-9) and r.bisection_stop is None
    assert r.bisections <= most  # bisection: 20
    assert abs(r.gamma_c - bis.gamma_c) <= 0.5 * (r.width + bis.width)
    if power == 1.0:  # (curved: K at gamma_c+ depends on where in the bracket gamma_c is)
        assert r.K_c == pytest.approx(kc, rel=1e-8)
    # every trial starts from the largest floppy strain seen so far (as in bisection)
    floppy = direction * np.floor(gc / 0.01) * 0.01
    for start, target in eng.steps[round(gc // 0.01) + 1:][:r.bisections]:
        assert start == floppy
        if abs(target) < abs(true):
            floppy = target
    assert floppy == r.gamma_lo


@pytest.mark.parametrize("residue", [0.0, 1e-13, -1e-13])
def test_settled_rigidity_decides_rigid_trials_early_and_converges_floppy_ones(small, residue):
    gc, kc = 0.123456789, 0.05
    full = critical_strain(Analytic(small, gc, kc, residue=residue), Protocol(bisections=20, settle=None))
    rows = []
    eng = Analytic(small, gc, kc, residue=residue)
    fast = critical_strain(eng, Protocol(bisections=20, settle=0.25), on_step=rows.append)
    # same classification of every trial, hence the same bracket
    assert (fast.gamma_lo, fast.gamma_hi) == (full.gamma_lo, full.gamma_hi)
    trials = [r for r in rows if r["phase"] in ("bracketing", "bisection")]
    for r in trials:
        if r["settled"]:
            assert r["rigid"] and abs(r["sigma_xy"]) >= 1e-9
        else:
            assert r["converged"]
    settled = [r for r in trials if r["settled"]]
    assert len(settled) >= 5 and not any(r["settled"] for r in rows if r["phase"] == "sweep")
    # a floppy trial runs the whole ladder 1e5 .. 10, then the full tolerance
    assert eng.loosens[:7] == [1.0, 1e5, 1e4, 1e3, 1e2, 10.0, 1.0]


def test_settled_rigidity_falls_back_to_full_relaxation_when_a_rung_fails(small):
    gc, kc = 0.05, 0.1
    full = critical_strain(Analytic(small, gc, kc), Protocol(bisections=5, excess_min=1e-3, settle=None))
    rows = []
    # step_to 6 is the first rigid bracketing trial (0.06): its first rung does not converge
    fast = critical_strain(Analytic(small, gc, kc, unconverged={6: 1}),
                           Protocol(bisections=5, excess_min=1e-3, settle=0.25),
                           on_step=rows.append)
    assert (fast.gamma_lo, fast.gamma_hi) == (full.gamma_lo, full.gamma_hi)
    first_rigid = next(r for r in rows if r["rigid"])
    assert first_rigid["gamma"] == pytest.approx(0.06)
    assert not first_rigid["settled"] and first_rigid["converged"]
    assert first_rigid["runs"] == 2  # the failed rung, then the full relaxation
    settled = [r for r in rows if r["settled"]]
    assert settled and all(r["runs"] == 2 for r in settled)  # rungs 1e5 and 1e4
    assert fast.minimizations == sum(r["runs"] for r in rows if r["phase"] != "initial"
                                     and r["phase"] != "sweep")


def test_settled_rigidity_is_not_fooled_by_a_stuck_residue(small):
    """A residue that does not change between rungs passes the settle test; the margin on
    the rung's force norm (and the sign of the shear) keeps it from being taken as rigid."""
    gc, kc, p = 0.123456789, 0.05, dict(bisections=20, settle=0.25)
    full = critical_strain(Analytic(small, gc, kc), Protocol(bisections=20, settle=None))
    for stuck in (5e-9, -5e-9):
        safe = critical_strain(Analytic(small, gc, kc, stuck=stuck), Protocol(**p))
        assert (safe.gamma_lo, safe.gamma_hi) == (full.gamma_lo, full.gamma_hi)
    fooled = critical_strain(Analytic(small, gc, kc, stuck=5e-9),
                             Protocol(**p, settle_margin=0.0))
    assert fooled.gamma_hi < full.gamma_lo


def test_unconverged_steps_are_retried_then_refused(small):
    eng = Analytic(small, 0.05, 0.1, unconverged={3: 2})
    r = critical_strain(eng, Protocol(retries=2, bisections=3, excess_min=1e-3, settle=None))
    assert r.minimizations == 6 + 3 + 2  # two extra relax() runs at the third step
    message = r"^minimization at gamma = 0\.0[23]\d* \(bracketing\) not converged after 3 runs"
    with pytest.raises(ConvergenceError, match=message):
        critical_strain(Analytic(small, 0.05, 0.1, unconverged={3: 3}), Protocol(retries=2, settle=None))
    with pytest.raises(ConvergenceError, match="after 1 runs") as err:
        critical_strain(Analytic(small, 0.05, 0.1, unconverged={1: 1}), Protocol(retries=0, settle=None))
    assert f"round-off floor ~{force_floor(small, 1.0):.1g} of this network" in str(err.value)


def test_unconverged_bisection_trial_ends_the_bisection_not_the_sample(small):
    """The third bisection trial never converges: gamma_c from the two steps done (the bracket
    wider, bisection_stop says why), the sweep as usual."""
    p = Protocol(retries=2, bisections=6, excess_min=1e-3, settle=None)
    # step_to 1-6 bracket (0.01 .. 0.06), 7.. bisect the positive direction
    run = run_sample(Analytic(small, 0.05, 0.1, unconverged={9: 3}, stalled=1e-6), p)
    c = run.critical[1]
    assert c.bisections == 2 and "(bisection) not converged after 3 runs" in c.bisection_stop
    assert c.width == pytest.approx(0.01 / 4) and c.gamma_lo < 0.05 + 1e-8 < c.gamma_hi
    assert c.K_c == pytest.approx(0.1, rel=1e-6) and c.sweep_stop is None
    assert run.critical[-1].bisections == 6 and run.critical[-1].bisection_stop is None
    assert len(run.table[(run.table["phase"] == "bisection") & (run.table["direction"] == 1)]) == 2


@pytest.mark.parametrize("point", [0, 2])
def test_unconverged_sweep_state_with_resolved_stress_is_kept(small, point):
    """sigma_xy ~ 0.1 x 1e-3 at a sweep point (first or third), fnorm 1e-11: 1000 fnorm / l is
    far below it, so the state is kept as it is (no retries) and the sweep goes on; K and K_c
    come from the converged states (the kept one's stress is off by 1e-6, which would show)."""
    protocol = Protocol(retries=2, bisections=3, excess_min=1e-3, settle=None)
    # step_to 1-6 bracket (0.01 .. 0.06), 7-9 bisect, 10.. sweep the positive direction
    run = run_sample(Analytic(small, 0.05, 0.1, unconverged={10 + point: 5}), protocol)
    assert run.critical[1].sweep_stop is None
    sweep = run.table[(run.table["phase"] == "sweep") & (run.table["direction"] == 1)]
    assert len(sweep) == len(protocol.excess_strains())
    kept = sweep[~sweep["converged"]]
    assert len(kept) == 1 and kept["runs"].iloc[0] == 1 and kept["fnorm"].iloc[0] == 1e-11
    assert kept["excess"].iloc[0] == pytest.approx(protocol.excess_strains()[point], rel=1e-6)
    assert np.isnan(kept["K"].iloc[0])
    assert np.allclose(sweep[sweep["converged"]]["K"], 0.1, rtol=1e-9)
    assert run.critical[1].K_c == pytest.approx(0.1, rel=1e-9) and 1 in run.histograms
    # critical_strain sweeps on to two converged points
    eng = Analytic(small, 0.05, 0.1, unconverged={10 + point: 5})
    assert critical_strain(eng, protocol).K_c == pytest.approx(0.1, rel=1e-9)
    assert len(eng.steps) == 9 + 2 + (point == 0)
    # keep_resolved=False: retried, still unconverged, the sweep ends there
    strict = run_sample(Analytic(small, 0.05, 0.1, unconverged={10 + point: 5}),
                        Protocol(retries=2, bisections=3, excess_min=1e-3, keep_resolved=False, settle=None))
    assert "(sweep) not converged after 3 runs" in strict.critical[1].sweep_stop


class _Torn(Analytic):
    """The k-th step_to stretches a bond beyond the engine's reach (a network torn apart)."""

    def __init__(self, *args, torn: int, error: type, **kwargs):
        super().__init__(*args, **kwargs)
        self.torn, self.error = torn, error

    def step_to(self, gamma: float, loosen: float = 1.0) -> StepResult:
        result = super().step_to(gamma, loosen)
        if len(self.steps) == self.torn:
            raise self.error("a bond stretched to 3.1, beyond the engine's reach", gamma=gamma)
        return result


@pytest.mark.parametrize("error", [MinimumImageError, LostAtomsError])
def test_a_bond_beyond_the_engine_s_reach_ends_that_sweep_and_keeps_the_rest(small, error):
    protocol = Protocol(retries=0, bisections=3, excess_min=1e-3, settle=None)
    whole = run_sample(Analytic(small, 0.05, 0.1), protocol)
    # step_to 1-6 bracket, 7-9 bisect, 10.. the positive sweep: its third point tears
    run = run_sample(_Torn(small, 0.05, 0.1, torn=12, error=error), protocol)
    pos, neg = run.critical[1], run.critical[-1]
    assert pos.sweep_stop.startswith("a bond stretched to 3.1") and neg.sweep_stop is None
    assert pos.gamma_c == whole.critical[1].gamma_c and pos.K_c == whole.critical[1].K_c
    sweep = run.table[(run.table["phase"] == "sweep") & (run.table["direction"] == 1)]
    assert len(sweep) == 2
    pd.testing.assert_frame_equal(
        run.table[run.table["direction"] == -1].drop(columns=["seconds", "cpu_seconds"])
        .reset_index(drop=True),
        whole.table[whole.table["direction"] == -1].drop(columns=["seconds", "cpu_seconds"])
        .reset_index(drop=True))


def test_unconverged_sweep_step_ends_that_sweep_and_keeps_the_rest(small):
    protocol = Protocol(retries=0, bisections=3, excess_min=1e-3, settle=None)
    # step_to 1-6 bracket (0.01 .. 0.06), 7-9 bisect, 10.. sweep the positive direction;
    # fnorm 1e-6 of the unconverged state: 1000 fnorm / l exceeds its stress (not resolved)
    run = run_sample(Analytic(small, 0.05, 0.1, unconverged={12: 1}, stalled=1e-6), protocol)
    pos, neg = run.critical[1], run.critical[-1]
    assert pos.sweep_stop.startswith("minimization at gamma = 0.05") and "(sweep)" in pos.sweep_stop
    assert neg.sweep_stop is None
    sweep = run.table[run.table["phase"] == "sweep"]
    assert (sweep["direction"] == 1).sum() == 2
    assert (sweep["direction"] == -1).sum() == len(protocol.excess_strains())
    assert pos.K_c == pytest.approx(0.1, rel=1e-9) and sorted(run.histograms) == [-1, 1]
    first = run_sample(Analytic(small, 0.05, 0.1, unconverged={10: 1}, stalled=1e-6), protocol)
    assert np.isnan(first.critical[1].K_c) and sorted(first.histograms) == [-1]


def test_rigid_at_zero_and_never_rigid_are_errors(small):
    with pytest.raises(ParameterError, match="^network: rigid already"):
        critical_strain(Analytic(small, -1.0, 0.1))
    with pytest.raises(ParameterError, match="^gamma_max:"):
        critical_strain(Analytic(small, 0.5, 0.1), Protocol(gamma_max=0.3, settle=None))
    with pytest.raises(ParameterError, match="^direction:"):
        critical_strain(Analytic(small, 0.5, 0.1), direction=0)


@pytest.mark.parametrize("kwargs, name", [
    ({"dgamma": 0.0}, "dgamma"), ({"threshold": -1e-9}, "threshold"),
    ({"bisections": 0}, "bisections"), ({"bisections": 2.5}, "bisections"),
    ({"gamma_max": 0.001}, "gamma_max"), ({"retries": -1}, "retries"),
    ({"excess_min": 0.0}, "excess_min"), ({"excess_max": 1e-7}, "excess_max"),
    ({"per_decade": 0}, "per_decade"), ({"psi_tol": -0.1}, "psi_tol"),
    ({"keep_resolved": 1}, "keep_resolved"),
    ({"bisections": 5, "excess_min": 1e-4}, "excess_min"), ({"settle": 1.0}, "settle"),
    ({"settle": 0.0}, "settle"), ({"settle_rungs": 1}, "settle_rungs"),
    ({"settle_margin": float("inf")}, "settle_margin"), ({"settle_margin": -1}, "settle_margin"),
    ({"search": "newton"}, "search")])
def test_protocol_validation(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}:"):
        Protocol(**kwargs)


def test_default_sweep_grid_is_8_per_decade():
    d = Protocol(settle=None).excess_strains()
    assert len(d) == 49 and d[0] == pytest.approx(1e-6) and d[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(d[1:] / d[:-1], 10 ** 0.125)


def test_finite_differences_recover_jump_and_power_law():
    """sigma = 0 below gamma_c, K_c D + A D^(1+f) above (D = gamma - gamma_c)."""
    gc, kc, amp, f = 0.27, 0.01, 0.3, 0.8
    excess = Protocol(settle=None).excess_strains()
    gamma = gc + excess
    sigma = kc * excess + amp * excess ** (1 + f)
    exact = kc + amp * (1 + f) * excess ** f
    K = differential_modulus(gamma, sigma)
    # interior: second-order central differences on the log grid
    np.testing.assert_allclose(K[1:-1], exact[1:-1], rtol=5e-3)
    # K_c: forward difference of the first two points, biased by at most K(D_2) - K_c > 0
    est = critical_modulus(gamma, sigma)
    assert est == K[0]
    assert 0 < est - kc <= exact[1] - kc
    assert est == pytest.approx(kc, rel=1e-2)
    # power law of K - K_c over three decades away from the ends
    window = (excess > 1e-5) & (excess < 1e-2)
    slope = np.polyfit(np.log(excess[window]), np.log(K[window] - est), 1)[0]
    assert slope == pytest.approx(f, abs=0.02)
    # mirrored sweep (negative shear): gamma decreasing, sigma negative, same K
    np.testing.assert_allclose(differential_modulus(-gamma, -sigma), K)
    assert np.isnan(critical_modulus(gamma[:1], sigma[:1]))


def test_chain_gamma_c_K_c_and_sweep_exact_with_lammps():
    net = zigzag_chain()
    gc = 0.6
    kc = gc ** 2 / (net.box.lengths[0] * (1 + gc ** 2) ** 1.5)
    p = Protocol(dgamma=0.05, bisections=20, excess_min=1e-5, excess_max=1e-1, per_decade=2, settle=None)
    with LammpsShear(net) as sim:
        run = run_sample(sim, p)
    t = run.table
    for d in (1, -1):
        c = run.critical[d]
        assert c.gamma_c == pytest.approx(d * gc, abs=1e-7)
        assert c.K_c == pytest.approx(kc, rel=1e-4)
        sweep = t[(t["direction"] == d) & (t["phase"] == "sweep")]
        np.testing.assert_allclose(sweep["excess"], p.excess_strains(), rtol=1e-6)
        np.testing.assert_allclose(sweep["sigma_xy"], chain_stress(sweep["gamma"].to_numpy(), net),
                                   rtol=1e-6)
        assert (sweep["psi"] == 1.0).all() and sweep["rigid"].all()
        np.testing.assert_allclose(sweep["M1"], np.abs(sweep["sigma_xy"]) * 4 *
                                   np.sqrt(1 + sweep["gamma"] ** 2) / sweep["gamma"].abs(),
                                   rtol=1e-6)
        # a taut straight chain deforms affinely: no nonaffinity after the first sweep step
        assert (sweep["dGamma"].iloc[1:] < 1e-8).all()
    floppy = t[~t["rigid"]]
    assert (floppy["psi"] == 0).all() and (floppy["sigma_xy"].abs() < 1e-9).all()
    assert t["converged"].all()
    assert set(run.histograms) == {1, -1}


def test_strained_box_matches_the_lammps_box():
    net = triangular(W=8, z=3.3, seed=5)
    with LammpsShear(net) as sim:
        for g in (0.3, 0.8, -0.9):
            sim.step_to(g)
            assert strained_box(net.box, g).shear_tilt == pytest.approx(sim.box.shear_tilt,
                                                                        abs=1e-9)


def test_gamma_c_lammps_equals_reference():
    """Same bisection code, both engines, a diluted W = 6 network: gamma_c to 1e-5 relative."""
    net = triangular(W=6, z=3.3, seed=1)
    p = Protocol(dgamma=0.05, bisections=15, settle=None)
    with LammpsShear(net) as sim:
        lmp = critical_strain(sim, p)
    ref = critical_strain(ReferenceShear(net), p)
    assert lmp.width / lmp.gamma_c < 1e-5  # the bracket resolves the tolerance
    assert lmp.gamma_c == pytest.approx(ref.gamma_c, rel=1e-5)
    assert lmp.K_c == pytest.approx(ref.K_c, rel=1e-4)
    assert 0.1 < lmp.gamma_c < 0.5 and lmp.K_c > 0


def test_sample_K_c_is_the_critical_strain_K_c():
    """run_sample and critical_strain estimate K_c by the same two relaxations."""
    net = triangular(W=8, z=3.3, seed=5)
    p = Protocol(dgamma=0.05, bisections=12, excess_min=1e-5, excess_max=1e-3, per_decade=1, settle=None)
    with LammpsShear(net) as sim:
        alone = critical_strain(sim, p)
    with LammpsShear(net) as sim:
        run = run_sample(sim, p, directions=(1,))
    assert run.critical[1].gamma_c == alone.gamma_c
    assert run.critical[1].K_c == pytest.approx(alone.K_c, rel=1e-9)
    sweep = run.table[run.table["phase"] == "sweep"]
    assert sweep["K"].iloc[0] == run.critical[1].K_c
    assert (sweep["psi"] > 0).all() and (sweep["dGamma"] > 0).all()


class _Killed(Exception):
    """Raised by an on_step callback to stop a run part-way, as a kill would."""


def _kill_after(n: int):
    rows = []

    def step(row: dict) -> None:
        rows.append(row)
        if len(rows) == n:
            raise _Killed
    return step


def _same_tables(a, b) -> None:
    cols = [c for c in a.columns if c not in ("seconds", "cpu_seconds")]
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)


def test_journal_resumes_a_killed_run_with_the_uninterrupted_result(small, tmp_path):
    p = Protocol(bisections=6, excess_min=1e-3, settle=None)
    full = run_sample(Analytic(small, 0.05, 0.1), p)
    path = tmp_path / "run.journal"
    with pytest.raises(_Killed):  # killed in the positive direction's bisection
        run_sample(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(9))
    with pytest.raises(_Killed):  # resumed, killed again in the negative sweep
        run_sample(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(60))
    seen = []
    eng = Analytic(small, 0.05, 0.1)
    resumed = run_sample(eng, p, journal=path, on_step=seen.append)
    _same_tables(full.table, resumed.table)
    for d in (1, -1):
        assert dataclasses.replace(resumed.critical[d], seconds={}) == \
            dataclasses.replace(full.critical[d], seconds={})
    assert len(seen) == len(full.table)  # replayed rows reach on_step too
    assert len(eng.steps) == len(full.table) - 60  # only the states after the journal relaxed
    assert resumed.seconds == pytest.approx(resumed.table["seconds"].sum())
    # CPU time as recorded when each state was relaxed, the replayed ones included
    assert (resumed.table["cpu_seconds"] >= 0).all()
    assert resumed.cpu_seconds == pytest.approx(resumed.table["cpu_seconds"].sum())
    assert sum(sum(c.cpu_seconds.values()) for c in resumed.critical.values()) == \
        pytest.approx(resumed.table["cpu_seconds"].iloc[1:].sum())  # all but gamma = 0


def test_journal_names_the_code_of_each_state(small, tmp_path, monkeypatch):
    """A journal resumed by edited code warns and its table says which code relaxed which
    state; resumed by the same code it does not warn."""
    import lmpfiber.protocol.runner
    import lmpfiber.records.journal
    from lmpfiber.provenance import code_digest
    p = Protocol(bisections=6, excess_min=1e-3, settle=None)
    path = tmp_path / "run.journal"
    for module in (lmpfiber.records.journal, lmpfiber.protocol.runner):
        monkeypatch.setattr(module, "code_digest", lambda: "0123456789ab")
    with pytest.raises(_Killed):
        run_sample(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(9))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same code: no warning
        with pytest.raises(_Killed):
            run_sample(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(12))
    monkeypatch.undo()
    with pytest.warns(MixedCodeWarning, match=r"resumed by lmpfiber code [0-9a-f]{12}, but "
                                              r"states in it were relaxed by code 0123456789ab"):
        resumed = run_sample(Analytic(small, 0.05, 0.1), p, journal=path)
    codes = resumed.table["code"]
    assert (codes.iloc[:12] == "0123456789ab").all()
    assert (codes.iloc[12:] == code_digest()).all() and len(codes) > 12
    with pytest.warns(MixedCodeWarning):  # a replay of the mixed journal warns again
        again = run_sample(Analytic(small, 0.05, 0.1), p, journal=path)
    _same_tables(resumed.table, again.table)


def test_code_digest_follows_the_code_not_its_documentation(tmp_path):
    """The digest is the same for the editable layout (decks beside the package) and a
    wheel's (decks inside it), ignores hidden files (an editor's dangling lock link), comments
    and docstrings, and changes with any code or deck command edit."""
    import shutil

    from lmpfiber.provenance import code_digest, code_folders, source_digest
    (package, _), (decks, _) = code_folders()
    skip = shutil.ignore_patterns("__pycache__", "templates")
    shutil.copytree(package, tmp_path / "a" / "lmpfiber", ignore=skip)
    shutil.copytree(decks, tmp_path / "a" / "templates")
    editable = [(tmp_path / "a" / "lmpfiber", "*.py"), (tmp_path / "a" / "templates", "*.lmp")]
    shutil.copytree(package, tmp_path / "b" / "lmpfiber", ignore=skip)
    shutil.copytree(decks, tmp_path / "b" / "lmpfiber" / "templates")
    wheel = [(tmp_path / "b" / "lmpfiber", "*.py"),
             (tmp_path / "b" / "lmpfiber" / "templates", "*.lmp")]
    first = source_digest(editable)
    assert first == code_digest() == source_digest(wheel)
    (tmp_path / "a" / "lmpfiber" / ".#errors.py").symlink_to("nobody@host.1234")
    assert source_digest(editable) == first
    errors = tmp_path / "a" / "lmpfiber" / "errors.py"
    text = errors.read_text()
    errors.write_text(text.replace('"""Base class of all lmpfiber errors."""',
                                   '"""Base class of all errors (reworded)."""  # a comment')
                      + "\n# a comment at the end\n")
    step = tmp_path / "a" / "templates" / "step.lmp"
    step.write_text("# a comment line\n" + step.read_text().replace("\n", "   # note\n", 1))
    assert source_digest(editable) == first
    errors.write_text(text + "\nLIMIT = 1\n")
    edited = source_digest(editable)
    assert edited != first
    step.write_text(step.read_text() + "print done\n")
    assert source_digest(editable) not in (first, edited)


def test_journal_from_before_code_and_cpu_records_resumes(small, tmp_path):
    """Entries written before they named their code and CPU time replay as code
    'unrecorded' with NaN CPU time (and a MixedCodeWarning); the result is unchanged."""
    p = Protocol(bisections=6, excess_min=1e-3, settle=None)
    path = tmp_path / "run.journal"
    with pytest.raises(_Killed):
        run_sample(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(9))
    header, entries = read_journal(path)
    for e in entries:
        e.pop("code")
        for row in (e.get("row"), e.get("failure")):
            if row is not None:
                row.pop("code", None)
                row.pop("cpu_seconds")
    write_journal(path, header, entries)
    with pytest.warns(MixedCodeWarning, match="relaxed by code unrecorded"):
        resumed = run_sample(Analytic(small, 0.05, 0.1), p, journal=path)
    assert (resumed.table["code"].iloc[:9] == "unrecorded").all()
    assert resumed.table["cpu_seconds"].iloc[:9].isna().all()
    assert resumed.table["cpu_seconds"].iloc[9:].notna().all()
    assert np.isnan(resumed.cpu_seconds)
    _same_tables(run_sample(Analytic(small, 0.05, 0.1), p).table.drop(columns="code"),
                 resumed.table.drop(columns="code"))


def test_journal_replays_a_failed_sweep_step(small, tmp_path):
    """A sweep step that fails (ConvergenceError, sweep_stop) is journaled: resumed in the
    other direction, the run replays the failure instead of relaxing that step again."""
    p = Protocol(retries=0, bisections=3, excess_min=1e-3, settle=None)
    stuck = dict(unconverged={12: 1}, stalled=1e-6)  # the third positive sweep point fails
    full = run_sample(Analytic(small, 0.05, 0.1, **stuck), p)
    assert full.critical[1].sweep_stop is not None
    path = tmp_path / "run.journal"
    with pytest.raises(_Killed):
        run_sample(Analytic(small, 0.05, 0.1, **stuck), p, journal=path,
                   on_step=_kill_after(len(full.table) - 2))
    eng = Analytic(small, 0.05, 0.1, **stuck)
    resumed = run_sample(eng, p, journal=path)
    _same_tables(full.table, resumed.table)
    assert resumed.critical[1].sweep_stop == full.critical[1].sweep_stop
    assert len(eng.steps) == 2  # the failed step was not tried again
    assert resumed.seconds > resumed.table["seconds"].sum()  # its time is counted


def test_journal_drops_a_torn_entry_and_refuses_another_run(small, tmp_path):
    p = Protocol(bisections=6, excess_min=1e-3, settle=None)
    path = tmp_path / "run.journal"
    with pytest.raises(_Killed):
        critical_strain(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(8))
    size = path.stat().st_size
    with open(path, "ab") as f:  # a kill while writing the next entry
        f.write(b"LMPJ\x05\x95torn")
    eng, whole = Analytic(small, 0.05, 0.1), Analytic(small, 0.05, 0.1)
    r = critical_strain(eng, p, journal=path)
    assert r == dataclasses.replace(critical_strain(whole, p), seconds=r.seconds)
    # the torn bytes cut off, not left before the states that followed: the journal reads
    # whole, one entry per state of the uninterrupted run (gamma = 0 and each step)
    assert path.stat().st_size > size
    assert len(read_journal(path)[1]) == len(whole.steps) + 1
    for other in (dict(protocol=Protocol(bisections=7, excess_min=1e-3, settle=None)),
                  dict(protocol=p, direction=-1)):
        with pytest.raises(ParameterError, match="^journal: .*belongs to another run"):
            critical_strain(Analytic(small, 0.05, 0.1), other["protocol"],
                            direction=other.get("direction", 1), journal=path)
    (tmp_path / "empty").write_bytes(b"")
    with pytest.raises(DataFileError, match="empty: empty file, not an lmpfiber journal"):
        critical_strain(Analytic(small, 0.05, 0.1), p, journal=tmp_path / "empty")


def test_journal_of_an_older_protocol_resumes(small, tmp_path):
    """A journal whose header lacks a Protocol field added since (``search``) is that field's
    default: it resumes a bisection, and is refused for an interpolated search."""
    p = Protocol(bisections=6, excess_min=1e-3, settle=None)
    path = tmp_path / "run.journal"
    with pytest.raises(_Killed):
        critical_strain(Analytic(small, 0.05, 0.1), p, journal=path, on_step=_kill_after(8))
    header, entries = read_journal(path)
    del header["protocol"]["search"]  # as written before the field existed
    write_journal(path, header, entries)
    with pytest.raises(ParameterError, match="^journal: .*belongs to another run"):
        critical_strain(Analytic(small, 0.05, 0.1), dataclasses.replace(p, search="interpolated"),
                        journal=path)
    eng, full = Analytic(small, 0.05, 0.1), Analytic(small, 0.05, 0.1)
    r = critical_strain(eng, p, journal=path)
    assert r == dataclasses.replace(critical_strain(full, p), seconds=r.seconds)
    assert len(eng.steps) == len(full.steps) - 7  # 8 states replayed: gamma = 0 and 7 steps


def test_journal_resume_with_lammps_is_exact(tmp_path):
    """Killed and resumed in a new LAMMPS instance: the same table as one run (LAMMPS
    restores positions and tilt exactly; FIRE and Newton are deterministic)."""
    net = triangular(W=6, z=3.3, seed=1)
    p = Protocol(dgamma=0.05, bisections=8, excess_min=1e-4, excess_max=1e-2, per_decade=2,
                 settle=0.25)
    with LammpsShear(net) as sim:
        full = run_sample(sim, p, directions=(1,))
    path = tmp_path / "run.journal"
    with LammpsShear(net) as sim, pytest.raises(_Killed):
        run_sample(sim, p, directions=(1,), journal=path, on_step=_kill_after(len(full.table) - 3))
    with LammpsShear(net) as sim:
        resumed = run_sample(sim, p, directions=(1,), journal=path)
    _same_tables(full.table, resumed.table)
    assert resumed.critical[1].gamma_c == full.critical[1].gamma_c


def _entries(path) -> int:
    """Entries of a journal file (after its header)."""
    return len(read_journal(path)[1])


def test_bending_journal_resumes_both_engines_exactly(diluted8, tmp_path):
    """Killed in the central-force bisection, resumed, killed in the bending sweep below
    gamma_c, resumed: one journal holds both engines' states in order; the same table and
    gamma_c as one run, and the resumed runs' seconds include the journal's."""
    p = Protocol(dgamma=0.05, bisections=6, excess_min=1e-2, excess_max=1e-1, per_decade=1, settle=None)

    def run(**kwargs):
        with LammpsShear(diluted8, minimizer=Minimizer(polish="newton")) as central, \
                LammpsShear(diluted8, kappa=1e-5) as bending:
            return run_bending_sample(central, bending, p, directions=(1,), **kwargs)

    seen = []
    full = run(on_step=seen.append)
    phases = [row["phase"] for row in seen]
    path = tmp_path / "bend.journal"
    for kill in (phases.index("bisection") + 2, phases.index("below") + 2):
        with pytest.raises(_Killed):
            run(journal=path, on_step=_kill_after(kill))
        assert _entries(path) == kill  # the killed state was journaled, nothing else
    relaxed = []
    resumed = run(journal=path, on_step=relaxed.append)
    assert [row["phase"] for row in relaxed] == phases  # replayed rows reach on_step too
    assert _entries(path) == len(phases)  # only the states after the journal were appended
    resumed = run(journal=path)
    _same_tables(full.table, resumed.table)
    assert resumed.critical[1].gamma_c == full.critical[1].gamma_c
    assert resumed.seconds["total"] == pytest.approx(
        resumed.seconds["central"] + resumed.seconds["bending"])
    assert resumed.seconds["bending"] == pytest.approx(resumed.table["seconds"].sum())
    assert resumed.cpu_seconds["bending"] == pytest.approx(resumed.table["cpu_seconds"].sum())
    assert resumed.cpu_seconds["total"] > resumed.cpu_seconds["bending"] > 0


class _Bar:
    """Stand-in for the CLI's tqdm bar: total and count only."""

    def __init__(self, total: int):
        self.total, self.n = total, 0

    def update(self, k: int) -> None:
        self.n += k

    def set_postfix_str(self, *args, **kwargs) -> None:
        pass


@pytest.mark.parametrize("search, stuck", [("bisection", {}), ("interpolated", {}),
                                           ("bisection", dict(unconverged={9: 3}, stalled=1e-6))])
def test_progress_bar_ends_full(small, search, stuck):
    """The CLI's bar (:func:`lmpfiber.cli.progress.protocol_steps`) starts from ``bisections`` trials per direction:
    bracketing steps add to its total, and the trials a direction does not use (an
    interpolated search, a bisection stop) leave it, so that it ends at its total."""
    from lmpfiber.cli.progress import protocol_steps
    p = Protocol(bisections=6, excess_min=1e-3, search=search, settle=None)
    bar = _Bar(1 + 2 * (p.bisections + len(p.excess_strains())))
    run = run_sample(Analytic(small, 0.05, 0.1, **stuck), p, on_step=protocol_steps(bar, p.bisections))
    trials = (run.table["phase"] == "bisection").sum()
    assert trials < 2 * p.bisections if search == "interpolated" or stuck \
        else trials == 2 * p.bisections
    assert bar.n == len(run.table) == bar.total
