"""The paper's per-sample protocol: critical strain by bisection, then a sweep from it.

Works with any :class:`lmpfiber.engines.base.ShearEngine` (LAMMPS or the scipy reference).

* **Rigidity test.** A relaxed state is rigid when |sigma_s| >= ``threshold``, with sigma_s the
  driven shear stress (sigma_xy in 2D, sigma_xz in 3D; energy/length^dim). Only converged
  minimizations are tested: a step that stops short of the engine's force tolerance is
  continued with up to ``retries`` further ``relax()`` calls from where it stopped (same
  settings); if it still has not converged, :class:`~lmpfiber.errors.ConvergenceError` is
  raised, so residue of an unfinished minimization is never taken for rigidity or floppiness
  (it ends the bracketing run, the bisection or the sweep, see those; sweep states, which are
  not classified, are kept when their stress is resolved).
  The threshold biases gamma_c by about threshold / K_c towards the rigid side (1e-7 for
  the defaults and K_c ~ 0.01).
* **Settled rigidity** (``settle``, bracketing and bisection trials only). Near gamma_c a rigid
  state takes ~1e6 FIRE iterations to converge, nearly all of them spent after its stress has
  settled (a slow descent across a nearly flat saddle plateau; W = 50: sigma_xy within 2e-3 of its
  converged value at force 2-norm 1e-8 after 10 % of the iterations). A trial is therefore
  relaxed along a ladder of tolerances 10^k x the engine's (k = ``settle_rungs`` .. 1) and
  declared rigid as soon as, at a converged rung with force norm f, sigma_s has the sign of
  the shear, s sigma_s >= threshold + ``settle_margin`` f / l^(dim-1) (l the mean rest length;
  f the force 2-norm of the rung's state (``StepResult.fnorm``, for every engine);
  the margin 1000 because an unfinished state near gamma_c can carry ~30 f / l^(dim-1) that a
  full relaxation removes: scipy reference, W = 6, sigma 2e-7 at max force 6e-9, floppy once
  converged; with margin 10 that trial was taken for rigid), and the last decade of force
  (rungs whose force norm fell by less than 0.3x are not compared) changed sigma_s by at most
  ``settle`` (|sigma_s| - threshold): if the later changes shrink at least geometrically
  (ratio <= 1/2 per decade; measured 0.007-0.4), sigma_s stays above the threshold. A
  converging floppy state's residual stress falls ~10x per decade and fails the change test;
  a residue that stays put fails the margin; floppy states are therefore always converged to
  the full tolerance. The table marks settled
  rows (``settled``, their ``converged`` refers to the rung). Off by default (``settle=None``:
  every trial converges); the saving and the agreement with full convergence are measured in
  ``benchmarks/results/settled_rigidity.md``. The states of the sweep are not settled: they
  converge to the full tolerance (or are kept with resolved stress, see Sweep).
* **Bracketing.** From the relaxed gamma = 0 state, step-wise shear by ``dgamma`` (sign =
  direction) until the first rigid state gamma_R; the step before is gamma_F.
* **Bisection.** ``bisections`` times: restore the last floppy configuration (positions and
  tilt, via ``save_state``/``restore_state``), shear it to the bracket midpoint, relax, test,
  halve the bracket. gamma_c is the midpoint of the final bracket [gamma_lo, gamma_hi]
  (gamma_lo floppy, gamma_hi rigid), width ``dgamma / 2**bisections``. A trial that does not
  converge (after the retries) ends the bisection early instead of the sample: gamma_c is the
  midpoint of the bracket reached, ``CriticalStrain.bisections`` the steps done and
  ``bisection_stop`` the error, and the sweep follows as usual (W = 100 seed 1, negative shear:
  a trial 3e-8 from gamma_c with sigma ~ 6e-9 stayed at force 2-norm 2.6e-10 for 3.4M
  iterations, ``benchmarks/results/near_critical.md``). A bracketing step that does not
  converge still raises.
* **Interpolated bisection** (``search="interpolated"``). The same bracket, trials and
  rigidity test, but a trial is placed where the rigid branch is predicted to cross the
  threshold instead of at the midpoint: just above gamma_c the stress is smooth and nearly
  linear, sigma_s ~ K_c (gamma - gamma_c) (K_c finite, the paper's Fig. 2), so interpolating
  the rigid trials nearest the bracket (inverse quadratic through three, the secant through
  two) predicts the crossing gamma*, and the trials go to gamma* -/+ half the target width
  ``dgamma / 2**bisections`` (:func:`interpolated_trial`). Safeguards: the midpoint is used
  while fewer than two rigid states are known, when the stress does not increase with the
  strain or the prediction falls outside the bracket, and whenever the bracket is wider than
  the schedule dgamma / 2**(n // 2) after n trials would have it, so the target width is
  reached in at most 2 ``bisections`` trials (on a concave branch the predictions fall short
  and it can take more trials than bisection). It stops at the target width: the bracket is as
  narrow as ``bisections`` halvings make it (``benchmarks/results/near_critical.md``). Its
  trials restart from other floppy states than bisection's, and near gamma_c the relaxed state
  depends on that history: W = 100 seed 1, positive shear, its gamma_c is 2.1e-6 (relative)
  above the bisection's (2.4e-6 with the session-6 Newton polish), with the same K_c and
  sigma(gamma - gamma_c); at W = 50 they agree to 2e-9.
* **Sweep.** From the last floppy configuration, shear step-wise to gamma_c + s Dgamma for
  log-spaced Dgamma (``excess_min`` .. ``excess_max``, ``per_decade`` points per decade),
  s = +1 or -1 the direction; each direction has its own gamma_c. A sweep state that stops
  short of the force tolerance but whose stress is resolved (shear's sign,
  s sigma_s >= threshold + ``settle_margin`` f / l^(dim-1), as in the settled-rigidity test)
  is kept as it is, its row ``converged = False`` and ``K`` NaN (K and K_c come from the
  converged states), and the sweep goes on from it. Such states exist: W = 50 seed 1 near
  gamma_c- + 3e-4 (sigma_xy ~ -6e-6), where FIRE and Newton crawl above ftol (a near-saddle
  whose descent is a large, nearly free motion of non-load-bearing parts, Hessian
  eigenvalues ~ -5e-12); kept after 1e6 iterations, two such states had sigma_xy within 4
  digits and 1.2 % of a run that converged them, and the later states matched it
  (``benchmarks/results/near_critical.md``); retries would cost millions of iterations
  more, and failing, end the sweep. A sweep step that neither
  converges (after the retries) nor resolves its stress ends that sweep, not the sample:
  the rows relaxed so far are kept and ``CriticalStrain.sweep_stop`` holds the error.
* **K_c = K at gamma_c+**: :func:`critical_modulus`, the first entry of
  :func:`lmpfiber.physics.shear.differential_modulus` on the sweep, i.e. the one-sided first-order
  difference (sigma_2 - sigma_1) / (gamma_2 - gamma_1) between the two converged sweep points
  nearest gamma_c (Dgamma = 1e-6 and 1.33e-6 by default). It uses rigid states only, so the small
  error of gamma_c does not enter; its bias is K(Dgamma ~ 1e-6) - K_c ~ (1e-6)^f.
* **Observables** of every relaxed state (one table row each): E, stresses, bond-force
  participation psi (:func:`lmpfiber.observables.forces.participation`; a floppy state has psi = 0,
  its bond forces being minimizer residue), moments M_1..M_3, and the differential
  nonaffinity dGamma of the step that produced the state, from the configuration it was
  sheared from (for bisection steps: the restored floppy one).
* **Bending sample** (:func:`run_bending_sample`): gamma_c of each direction from a
  central-force engine as above, then the same network with bending (kappa > 0) sheared
  through gamma_c - s Dgamma (Dgamma descending, phase ``below``) and on through
  gamma_c + s Dgamma (ascending, phase ``above``); K per side.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pandas as pd

from ..physics.bending import reduced_kappa
from ..physics.conventions import force_floor, shear_component
from ..errors import ConvergenceError, ParameterError, check_integer, check_range
from ..records.journal import UNRECORDED, Journal, fingerprint
from ..observables.forces import (PSI_REL_TOL, bond_tensions, force_histogram, force_moments, participation)
from ..observables.nonaffinity import differential_nonaffinity, nonaffine_displacements
from ..provenance import code_digest
from ..engines.base import ShearEngine, StepResult
from ..physics.shear import differential_modulus

#: Settled rigidity compares two rungs only if the force norm fell by this factor between them.
_SETTLE_DECADE = 0.3
#: Phases of the protocol, in the order they run for each direction.
PHASES = ("bracketing", "bisection", "sweep")
#: Placements of the trials inside the bracket (Protocol.search).
SEARCHES = ("bisection", "interpolated")


@dataclass(frozen=True)
class Protocol:
    """Settings of :func:`run_sample` and :func:`critical_strain`.

    dgamma      bracketing strain step (> 0)
    threshold   rigidity threshold on |sigma_s| (energy/length^dim, mu = 1 units)
    bisections  number of bisection steps (>= 1)
    gamma_max   bracketing gives up beyond |gamma| = gamma_max
    retries     extra ``relax()`` calls for a step that did not converge (>= 0; none for a
                sweep state kept with resolved stress)
    excess_min, excess_max, per_decade  sweep grid Dgamma = gamma - gamma_c (log-spaced)
    psi_tol     relative tolerance of the participation ratio psi
    settle      settled-rigidity factor in (0, 1) (module docstring), None: off
    settle_rungs  first rung of the settled-rigidity ladder, 10^settle_rungs x the engine's
                force tolerance (>= 2: the test compares two rungs)
    settle_margin  residue margin of the settled-rigidity test and of the resolved stress of
                a kept sweep state (>= 0, module docstring)
    keep_resolved  keep a sweep state that stops short of the force tolerance when its stress
                is resolved (module docstring, Sweep); False: it is retried and, still
                unconverged, ends the sweep
    search      placement of the trials inside the bracket: ``"bisection"`` (midpoints,
                ``bisections`` of them) or ``"interpolated"`` (module docstring: the same
                target width dgamma / 2**bisections, in fewer trials near gamma_c)
    """

    dgamma: float = 0.01
    threshold: float = 1e-9
    bisections: int = 20
    gamma_max: float = 2.0
    retries: int = 2
    excess_min: float = 1e-6
    excess_max: float = 1.0
    per_decade: int = 8
    psi_tol: float = PSI_REL_TOL
    settle: float | None = None
    settle_rungs: int = 5
    settle_margin: float = 1000.0
    keep_resolved: bool = True
    search: str = "bisection"

    def __post_init__(self):
        check_range("dgamma", float(self.dgamma), 0.0, lo_open=True)
        check_range("threshold", float(self.threshold), 0.0, lo_open=True)
        check_integer("bisections", self.bisections, 1)
        check_range("gamma_max", float(self.gamma_max), float(self.dgamma))
        check_integer("retries", self.retries, 0)
        check_range("excess_min", float(self.excess_min), 0.0, lo_open=True)
        check_range("excess_max", float(self.excess_max), float(self.excess_min), lo_open=True)
        half_width = self.dgamma / 2 ** (self.bisections + 1)
        if self.excess_min <= half_width:
            raise ParameterError("excess_min", f"must exceed half the final bracket width, "
                                 f"dgamma / 2**(bisections + 1) = {half_width:.3g}, so that "
                                 f"the sweep starts above gamma_c; got {self.excess_min:g}")
        check_integer("per_decade", self.per_decade, 1)
        check_range("psi_tol", float(self.psi_tol), 0.0)
        if self.settle is not None:
            check_range("settle", float(self.settle), 0.0, 1.0, lo_open=True, hi_open=True)
        check_integer("settle_rungs", self.settle_rungs, 2)
        check_range("settle_margin", float(self.settle_margin), 0.0, hi=float("inf"),
                    hi_open=True)
        if not isinstance(self.keep_resolved, bool):
            raise ParameterError("keep_resolved", f"must be True or False, got "
                                                  f"{self.keep_resolved!r}")
        if self.search not in SEARCHES:
            raise ParameterError("search", f"must be one of {', '.join(SEARCHES)}, got "
                                           f"{self.search!r}")

    @property
    def target_width(self) -> float:
        """Width of the final bracket, dgamma / 2**bisections (strain)."""
        return self.dgamma / 2 ** self.bisections

    def excess_strains(self) -> np.ndarray:
        """Sweep grid Dgamma: log-spaced from excess_min to excess_max (both included), about
        ``per_decade`` points per decade."""
        decades = np.log10(self.excess_max / self.excess_min)
        n = max(1, int(round(self.per_decade * decades)))
        return np.logspace(np.log10(self.excess_min), np.log10(self.excess_max), n + 1)


@dataclass(frozen=True)
class CriticalStrain:
    """Result of one direction: critical strain, bracket, K_c and the cost.

    direction       +1 (positive shear) or -1
    gamma_c         midpoint of the final bracket (signed strain)
    gamma_lo        floppy end of the final bracket; ``gamma_hi`` its rigid end
    width           |gamma_hi - gamma_lo|
    K_c             K at gamma_c+ (:func:`critical_modulus`), mu/l0 units (energy/length^dim)
    minimizations   minimizer runs spent finding gamma_c (bracketing + bisection, retries
                    included); ``iterations`` their minimizer iterations
    floppy_sigma_max  largest |sigma_s| of the states classified floppy (minimizer residue,
                    or a state just above gamma_c whose stress is still below the threshold)
    seconds         wall time per phase (bracketing, bisection, sweep): the sum of its
                    states' ``seconds`` and of its failed steps' (those replayed from a
                    journal included)
    cpu_seconds     the same for the process (CPU) time; NaN when a replayed journal
                    predates it
    sweep_stop      None if the sweep reached excess_max; else the message of the
                    ConvergenceError that ended it (its rows so far are kept; K_c is NaN with fewer than two converged
                    points)
    bisections      bisection trials done: the protocol's (search "interpolated": as many as
                    the target width took, at most twice that), or fewer when one failed
    bisection_stop  None, or the message of the ConvergenceError of the trial that ended the
                    bisection early
                    (gamma_c, bracket and width are those of the steps done)
    """

    direction: int
    gamma_c: float
    gamma_lo: float
    gamma_hi: float
    width: float
    K_c: float
    minimizations: int
    iterations: int
    bisections: int
    floppy_sigma_max: float
    # timings do not enter equality: a rerun or resumed run gives an equal result
    seconds: dict[str, float] = field(default_factory=dict, compare=False)
    cpu_seconds: dict[str, float] = field(default_factory=dict, compare=False)
    sweep_stop: str | None = None
    bisection_stop: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def interpolated_trial(lo: float, hi: float, rigid: list[tuple[float, float]],
                       threshold: float, target: float, stalled: bool = False) -> float:
    """Next trial strain of the interpolated bisection (module docstring), in strain
    u = s gamma along the shear (lo < hi: floppy and rigid ends of the bracket).

    ``rigid``: (u, s sigma_s) of the rigid states found (hi among them). u* is where
    s sigma_s = ``threshold`` by inverse quadratic interpolation u(s sigma_s) through the
    three rigid states nearest the bracket (the secant through two while only two are known,
    or when the three are not increasing); the trial is u* - target/2 while lo is not yet
    within target/4 of it, else u* + target/2. The midpoint instead when ``stalled`` (behind
    the caller's halving schedule), with fewer than two rigid states, a stress that does not
    increase with u, or a trial not inside (lo + target/4, hi - target/4).
    """
    mid = 0.5 * (lo + hi)
    nearest = sorted(rigid)[:3]
    if stalled or len(nearest) < 2:
        return mid
    u, f = np.array(nearest).T
    if len(u) == 3 and not np.all(np.diff(f) > 0):
        u, f = u[:2], f[:2]
    if not f[1] > f[0]:
        return mid
    # Lagrange form of u(f) through the points, at f = threshold (the secant for two)
    star = sum(u[i] * np.prod([(threshold - f[j]) / (f[i] - f[j])
                               for j in range(len(u)) if j != i]) for i in range(len(u)))
    trial = star - 0.5 * target if star - 0.5 * target - lo > 0.25 * target \
        else star + 0.5 * target
    return float(trial) if lo + 0.25 * target < trial < hi - 0.25 * target else mid


def critical_modulus(gamma: np.ndarray, sigma: np.ndarray) -> float:
    """K at gamma_c+ from a sweep that starts just above gamma_c (gamma ordered away from it):
    ``differential_modulus(gamma, sigma)[0]``, the one-sided difference between the first two
    points. NaN for fewer than two points."""
    return float(differential_modulus(gamma, sigma)[0]) if len(gamma) else float("nan")


class _Runner:
    """One engine driven through the protocol: relaxes, retries, tests, observes, records."""

    def __init__(self, engine: ShearEngine, protocol: Protocol,
                 on_step: Callable[[dict], None] | None, journal: Journal | None = None):
        self.engine = engine
        self.p = protocol
        self.on_step = on_step
        self.journal = journal
        self.network = engine.network
        self.mu = float(engine.mu)
        self.component = shear_component(self.network.dim)
        self.length = float(self.network.rest_lengths.mean())
        self.rows: list[dict] = []
        self.failures: list[dict] = []  # steps that raised ConvergenceError (with seconds)
        self.forces: np.ndarray | None = None  # bond tensions of the last relaxed state

    def relaxed(self, gamma: float | None, phase: str, direction: int, *,
                settle: bool = False, resolved: bool = False) -> tuple[StepResult, bool]:
        """Shear to ``gamma`` (None: stay) and relax; retry; record a row; return (step, rigid).
        ``settle``: a trial, which may be declared rigid once its stress has settled.
        ``resolved``: a sweep state, kept unconverged (no retries) when its stress is
        resolved (:meth:`_resolved`) and the protocol's ``keep_resolved`` is on."""
        if self.journal is not None and self.journal.replay:
            return self._replayed(gamma, phase, direction)
        t0, c0 = time.perf_counter(), time.process_time()
        resolved = resolved and self.p.keep_resolved
        start, start_gamma = self.engine.positions(), self.engine.gamma
        step, settled, runs = None, False, 0
        if settle and self.p.settle is not None:
            step, settled, runs = self._settle(gamma, direction)
            gamma = None
        if not settled:
            more = self.engine.relax() if gamma is None else self.engine.step_to(gamma)
            step = more if step is None else _combined(step, more)
            runs += 1
            for _ in range(self.p.retries):
                if step.converged or (resolved and self._resolved(step, direction)):
                    break
                step = _combined(step, self.engine.relax(), "relax again")
                runs += 1
        if not step.converged and not (resolved and self._resolved(step, direction)):
            failure = {"phase": phase, "direction": direction, "gamma": step.gamma,
                       "seconds": time.perf_counter() - t0,
                       "cpu_seconds": time.process_time() - c0, "error": (
                f"minimization at gamma = {step.gamma:.17g} ({phase}) not converged after "
                f"{runs} runs: stop '{step.stop}', fnorm {step.fnorm:.3g}, fmax {step.fmax:.3g}, "
                f"{step.iterations} iterations; raise the engine's iteration cap, or, if fnorm "
                f"is near the force 2-norm round-off floor ~{force_floor(self.network, self.mu):.1g}"
                f" of this network, its force tolerance (or lengthen its shortest bonds)")}
            if self.journal is not None:
                self.journal.append({"failure": failure})
            self.failures.append(failure)
            raise ConvergenceError(failure["error"])
        sigma = step.sigma(self.component)
        rigid = abs(sigma) >= self.p.threshold
        pos = self.engine.positions()
        box = self.engine.box
        f = bond_tensions(self.network, pos, box, self.mu)
        self.forces = f
        dgamma = step.gamma - start_gamma
        dGamma = float("nan")
        if dgamma != 0:
            u = nonaffine_displacements(start, pos, box, dgamma)
            dGamma = differential_nonaffinity(u, dgamma, self.length)
        moments = force_moments(f)
        row = {"direction": direction, "phase": phase, **step.as_row(), "rigid": rigid,
               "runs": runs, "settled": settled,
               "psi": participation(f, self.p.psi_tol) if rigid else 0.0,
               "M1": moments[1], "M2": moments[2], "M3": moments[3],
               "step_dgamma": dgamma, "dGamma": dGamma, "seconds": time.perf_counter() - t0,
               "cpu_seconds": time.process_time() - c0, "code": code_digest()}
        if self.journal is not None:
            self.journal.append({"step": step, "rigid": rigid, "row": row, "forces": f,
                                 "state": self.engine.save_state()})
        self.rows.append(row)
        if self.on_step is not None:
            self.on_step(row)
        return step, rigid

    def _replayed(self, gamma: float | None, phase: str, direction: int
                  ) -> tuple[StepResult, bool]:
        """:meth:`relaxed` answered by the journal's next entry: its engine state restored, its
        row recorded, no relaxation; or its failure raised again."""
        entry = self.journal.replay.popleft()
        row = entry.get("failure") or entry["row"]
        row = {**row, "cpu_seconds": row.get("cpu_seconds", float("nan"))}  # older journals
        if (row["phase"], row["direction"]) != (phase, direction) or (
                gamma is not None and not np.isclose(row["gamma"], gamma, rtol=1e-12, atol=0)):
            raise ParameterError("journal", f"{self.journal.path}: after {len(self.rows)} "
                                 f"states it holds {row['phase']} at gamma = {row['gamma']!r}, "
                                 f"this run asks for {phase} at gamma = {gamma!r}")
        if "failure" in entry:
            self.failures.append(row)
            raise ConvergenceError(row["error"])
        self.engine.restore_state(entry["state"])
        self.forces = entry["forces"]
        row["code"] = entry.get("code", UNRECORDED)
        self.rows.append(row)
        if self.on_step is not None:
            self.on_step(row)
        return entry["step"], entry["rigid"]

    def _resolved(self, step: StepResult, direction: int) -> bool:
        """Is the stress of an unconverged state resolved: the shear's sign and
        s sigma_s >= threshold + settle_margin f / l^(dim-1), far above what minimizer
        residue can carry (module docstring: the margin of settled rigidity and of kept
        sweep states)?"""
        margin = self.p.settle_margin / self.length ** (self.network.dim - 1)
        return direction * step.sigma(self.component) >= self.p.threshold + margin * step.fnorm

    def _settle(self, gamma: float | None, direction: int) -> tuple[StepResult, bool, int]:
        """The settled-rigidity ladder (module docstring) from the current state, sheared
        to ``gamma`` first unless None: (step of the last rung, True if declared rigid,
        minimizer runs). Two rungs are compared only when the force norm fell by at least
        ``_SETTLE_DECADE`` between them (a rung already met does no work)."""
        p, comp = self.p, self.component
        step, previous = None, None  # previous: (sigma_s, fnorm) of the last compared rung
        runs = 0
        for k in range(p.settle_rungs, 0, -1):
            loosen = 10.0 ** k
            more = (self.engine.step_to(gamma, loosen) if step is None and gamma is not None
                    else self.engine.relax(loosen))
            step = more if step is None else _combined(step, more, f"rung {loosen:g}")
            runs += 1
            if not more.converged:
                return step, False, runs
            sigma = step.sigma(comp)
            if previous is not None:
                if step.fnorm > _SETTLE_DECADE * previous[1]:
                    continue
                if (self._resolved(step, direction)
                        and abs(sigma - previous[0]) <= p.settle * (abs(sigma) - p.threshold)):
                    return step, True, runs
            previous = (sigma, step.fnorm)
        return step, False, runs

    def direction(self, direction: int, excess: np.ndarray, enough: int | None = None
                  ) -> tuple[CriticalStrain, np.ndarray]:
        """Bracket, bisect and sweep one direction from the current (gamma = 0) state; the
        sweep stops early once ``enough`` of its states converged (None: all of ``excess``).

        Returns the result and the bond tensions at the first converged sweep point
        (gamma_c+)."""
        p, eng = self.p, self.engine
        first_row = len(self.rows)
        floppy_max = 0.0
        floppy = eng.save_state()
        lo = eng.gamma
        k = 0
        while True:
            k += 1
            gamma = direction * k * p.dgamma
            if abs(gamma) > p.gamma_max + 1e-12:
                raise ParameterError("gamma_max", f"no rigid state found up to |gamma| = "
                                                  f"{p.gamma_max:g} (direction {direction:+d})")
            step, rigid = self.relaxed(gamma, "bracketing", direction, settle=True)
            if rigid:
                hi = gamma
                break
            floppy_max = max(floppy_max, abs(step.sigma(self.component)))
            floppy, lo = eng.save_state(), gamma

        bisection_stop, bisected = None, 0
        interpolated = p.search == "interpolated"
        branch = [(direction * hi, direction * step.sigma(self.component))]  # rigid (u, s sigma)
        width0 = abs(hi - lo)
        for n in range(2 * p.bisections if interpolated else p.bisections):
            if interpolated:
                if abs(hi - lo) <= p.target_width + 4 * np.spacing(max(abs(lo), abs(hi))):
                    break
                # behind the schedule width_n <= width_0 / 2**(n // 2): a midpoint keeps it,
                # so 2 bisections trials reach the target width
                stalled = abs(hi - lo) > width0 / 2 ** ((n + 1) // 2)
                mid = direction * interpolated_trial(direction * lo, direction * hi, branch,
                                                     p.threshold, p.target_width, stalled)
            else:
                mid = 0.5 * (lo + hi)
            eng.restore_state(floppy)
            try:
                step, rigid = self.relaxed(mid, "bisection", direction, settle=True)
            except ConvergenceError as err:  # the bracket so far stands, wider than asked
                bisection_stop = str(err)
                break
            bisected += 1
            if rigid:
                hi = mid
                branch.append((direction * mid, direction * step.sigma(self.component)))
            else:
                floppy_max = max(floppy_max, abs(step.sigma(self.component)))
                floppy, lo = eng.save_state(), mid
        spent = self.rows[first_row:]

        gamma_c = 0.5 * (lo + hi)
        eng.restore_state(floppy)
        sweep_start = len(self.rows)
        at_critical, sweep_stop = None, None
        converged = 0
        for d in excess:
            try:
                step, _ = self.relaxed(gamma_c + direction * float(d), "sweep", direction,
                                       resolved=True)
            except ConvergenceError as err:  # gamma_c and the states relaxed so far stand
                sweep_stop = str(err)
                break
            if step.converged:
                converged += 1
                if at_critical is None:
                    at_critical = self.forces
                if enough is not None and converged >= enough:
                    break
        done = self.rows[first_row:] + [f for f in self.failures if f["direction"] == direction]
        seconds, cpu_seconds = ({phase: sum(r[key] for r in done if r["phase"] == phase)
                                 for phase in PHASES} for key in ("seconds", "cpu_seconds"))
        gam, sig = self._modulus(self.rows[sweep_start:])
        self._mark_excess(self.rows[first_row:], direction, gamma_c)
        result = CriticalStrain(
            direction=direction, gamma_c=gamma_c, gamma_lo=lo, gamma_hi=hi, width=abs(hi - lo),
            K_c=critical_modulus(gam, sig), minimizations=sum(r["runs"] for r in spent),
            iterations=sum(r["iterations"] for r in spent), bisections=bisected,
            floppy_sigma_max=floppy_max, seconds=seconds, cpu_seconds=cpu_seconds,
            sweep_stop=sweep_stop, bisection_stop=bisection_stop)
        return result, at_critical

    def sides(self, direction: int, gamma_c: float, excess: np.ndarray) -> None:
        """From the current (gamma = 0) state: shear to gamma_c - s Dgamma for the Dgamma of
        ``excess`` below |gamma_c|, descending (phase ``below``), then on to gamma_c + s Dgamma,
        ascending (``above``); s = ``direction``. K per side."""
        below = excess[excess < abs(gamma_c)][::-1]
        for phase, signed in (("below", -below), ("above", excess)):
            first = len(self.rows)
            for d in signed:
                self.relaxed(gamma_c + direction * float(d), phase, direction)
            self._modulus(self.rows[first:])
            self._mark_excess(self.rows[first:], direction, gamma_c)

    def _modulus(self, rows: list[dict]) -> tuple[np.ndarray, np.ndarray]:
        """Set K = d sigma_s / d gamma on the converged ones of consecutive ``rows`` (NaN on a
        state kept unconverged, whose stress can be off by ~1 %); return their gamma, sigma_s."""
        used = [r for r in rows if r["converged"]]
        gam = np.array([r["gamma"] for r in used])
        sig = np.array([r[f"sigma_{self.component}"] for r in used])
        for r in rows:
            r["K"] = float("nan")
        for r, K in zip(used, differential_modulus(gam, sig)):
            r["K"] = float(K)
        return gam, sig

    @staticmethod
    def _mark_excess(rows: list[dict], direction: int, gamma_c: float) -> None:
        """gamma_c and excess = direction (gamma - gamma_c): > 0 on the rigid side."""
        for r in rows:
            r["gamma_c"] = gamma_c
            r["excess"] = direction * (r["gamma"] - gamma_c)

    def table(self) -> pd.DataFrame:
        table = pd.DataFrame(self.rows)
        front = ["direction", "phase", "gamma", "gamma_c", "excess", "energy"]
        rest = [c for c in table.columns if c not in front]
        return table[[c for c in front if c in table] + rest]


def _combined(first: StepResult, then: StepResult, label: str = "then") -> StepResult:
    """``then`` with the iterations, evaluations and stop chain of ``first`` prepended."""
    return dataclasses.replace(then, iterations=first.iterations + then.iterations,
                               evaluations=first.evaluations + then.evaluations,
                               stop=f"{first.stop}; {label}: {then.stop}")


def _start(runner: _Runner) -> Any:
    """Relax at gamma = 0, refuse a network that is already rigid; return the saved state."""
    if runner.engine.gamma != 0:
        raise ParameterError("engine", f"must start at gamma = 0, is at {runner.engine.gamma!r}")
    step, rigid = runner.relaxed(None, "initial", 0)
    if rigid:
        raise ParameterError("network", f"rigid already at gamma = 0 (|sigma_{runner.component}|"
                                        f" = {abs(step.sigma(runner.component)):.3g} >= "
                                        "threshold): there is no floppy-to-rigid transition")
    return runner.engine.save_state()


def _check_direction(direction: int) -> int:
    if direction not in (1, -1):
        raise ParameterError("direction", f"must be +1 or -1, got {direction!r}")
    return int(direction)


def _each_direction(runner: _Runner, directions: tuple[int, ...],
                    run: Callable[[int], Any]) -> dict[int, Any]:
    """Relax at gamma = 0 (:func:`_start`), then ``run(d)`` for each direction, each from
    the relaxed gamma = 0 state; results keyed by direction."""
    directions = tuple(_check_direction(d) for d in directions)
    state0 = _start(runner)
    results = {}
    for i, d in enumerate(directions):
        if i:
            runner.engine.restore_state(state0)
        results[d] = run(d)
    return results


def critical_strain(engine: ShearEngine, protocol: Protocol = Protocol(), *,
                    direction: int = 1, on_step: Callable[[dict], None] | None = None,
                    journal: str | os.PathLike | None = None) -> CriticalStrain:
    """gamma_c, bracket and K_c of one direction; the sweep stops at its first two converged
    points (all K_c needs). ``engine`` must hold the undeformed network (gamma = 0).
    ``journal``: file of :class:`lmpfiber.records.journal.Journal`, resumes a killed run."""
    direction = _check_direction(direction)
    runner = _Runner(engine, protocol, on_step,
                     _journal(journal, "critical_strain", engine, protocol, (direction,)))
    return _critical_strains(runner, (direction,))[direction]


def _journal(path: str | os.PathLike | None, kind: str, engine: ShearEngine,
             protocol: Protocol, directions: tuple[int, ...],
             bending: ShearEngine | None = None) -> Journal | None:
    """The journal at ``path`` (None: no journal) of this run: its header names the kind of
    run, the protocol, directions, network, the engine's type and settings (LAMMPS version
    included; those of the ``bending`` engine too, if any) and the lmpfiber version."""
    if path is None:
        return None
    from .. import __version__
    header = {"kind": kind, "protocol": dataclasses.asdict(protocol),
              "directions": tuple(directions), "network": fingerprint(engine.network),
              "engine": _engine_settings(engine), "lmpfiber": __version__}
    if bending is not None:
        header["bending_engine"] = _engine_settings(bending)
    return Journal(path, header, _with_protocol_defaults)


def _with_protocol_defaults(header: Any) -> Any:
    """A journal header with the Protocol fields its writer did not have yet set to their
    defaults (a journal of a run before ``search`` existed was a bisection)."""
    if not (isinstance(header, dict) and isinstance(header.get("protocol"), dict)):
        return header
    return {**header, "protocol": {**dataclasses.asdict(Protocol()), **header["protocol"]}}


def _engine_settings(engine: ShearEngine) -> dict[str, Any]:
    settings = {name: getattr(engine, name) for name in ("mu", "kappa", "ftol", "gtol",
                                                          "maxiter", "newton_maxiter",
                                                          "comm_cutoff", "lammps_version")
                if hasattr(engine, name)}
    if dataclasses.is_dataclass(getattr(engine, "minimizer", None)):
        settings["minimizer"] = dataclasses.asdict(engine.minimizer)
    return {"type": type(engine).__name__, **settings}


def _critical_strains(runner: _Runner, directions: tuple[int, ...]) -> dict[int, CriticalStrain]:
    excess = runner.p.excess_strains()
    return _each_direction(runner, directions, lambda d: runner.direction(d, excess, 2)[0])


@dataclass(frozen=True)
class SampleRun:
    """Everything :func:`run_sample` measured.

    table       one row per relaxed state (columns: see :func:`run_sample`)
    critical    the :class:`CriticalStrain` of each direction, keyed +1 and -1
    histograms  per direction, (edges, density) of f/<|f|> at the first sweep point (gamma_c+);
                no entry for a direction whose sweep stopped before it
    seconds     wall time of the relaxations (the table's ``seconds`` and failed steps',
                those replayed from a journal included)
    cpu_seconds the same for the process (CPU) time, ``cpu_seconds`` (NaN when a replayed
                journal predates it)
    """

    table: pd.DataFrame
    critical: dict[int, CriticalStrain]
    histograms: dict[int, tuple[np.ndarray, np.ndarray]]
    seconds: float
    cpu_seconds: float = float("nan")


def run_sample(engine: ShearEngine, protocol: Protocol = Protocol(), *,
               directions: tuple[int, ...] = (1, -1),
               on_step: Callable[[dict], None] | None = None,
               journal: str | os.PathLike | None = None) -> SampleRun:
    """The full protocol on one network: relax at gamma = 0, then for each direction bracket,
    bisect and sweep, each direction from the relaxed gamma = 0 state. ``journal``: file of
    :class:`lmpfiber.records.journal.Journal`; a run killed part-way resumes from it where it stopped,
    with the result of an uninterrupted run (the caller deletes it once the record is written).

    Table columns: direction (0 for the initial state), phase (initial, bracketing,
    bisection, sweep), gamma, gamma_c, excess = direction (gamma - gamma_c), energy,
    sigma_xx .. sigma_yz, K (converged sweep rows, :func:`lmpfiber.physics.shear.differential_modulus`
    per direction; NaN elsewhere), the minimizer's iterations, evaluations, fnorm, fmax, stop,
    converged (False on a sweep state kept with resolved stress), runs
    (minimizer runs: 1 + retries used, plus the rungs of a settled-rigidity ladder), settled
    (rigid by settled stress, not converged to the full tolerance), rigid, psi, M1, M2, M3,
    step_dgamma (strain of the step that made the state), dGamma (its differential
    nonaffinity, NaN for the initial state), seconds (wall time of its relaxation),
    cpu_seconds (its process time, LAMMPS included: the measure on a shared machine) and code
    (:func:`lmpfiber.provenance.code_digest` of the code that relaxed it; a journal resumed
    by edited code mixes codes).
    """
    directions = tuple(_check_direction(d) for d in directions)
    runner = _Runner(engine, protocol, on_step,
                     _journal(journal, "run_sample", engine, protocol, directions))
    excess = protocol.excess_strains()
    results = _each_direction(runner, directions, lambda d: runner.direction(d, excess))
    critical = {d: c for d, (c, _) in results.items()}
    histograms = {d: force_histogram(forces) for d, (_, forces) in results.items()
                  if forces is not None}
    return SampleRun(runner.table(), critical, histograms, _seconds(runner.rows, runner.failures),
                     _seconds(runner.rows, runner.failures, "cpu_seconds"))


@dataclass(frozen=True)
class BendingRun:
    """Everything :func:`run_bending_sample` measured.

    table          one row per relaxed state of the bending engine (see :func:`run_bending_sample`)
    critical       the central-force :class:`CriticalStrain` of each direction (keyed +1, -1):
                   the gamma_c the sweeps are centred on
    kappa          bending rigidity (energy x length)
    l0             mean rest length (length)
    kappa_reduced  kappa~ = kappa / (mu l0^2)
    seconds        wall time of the relaxations: ``central`` (finding gamma_c), ``bending``
                   (the sweeps), ``total`` (those replayed from a journal included)
    cpu_seconds    the same for the process (CPU) time (NaN from journals that predate it)
    """

    table: pd.DataFrame
    critical: dict[int, CriticalStrain]
    kappa: float
    l0: float
    kappa_reduced: float
    seconds: dict[str, float]
    cpu_seconds: dict[str, float] = field(default_factory=dict)


def run_bending_sample(central: ShearEngine, bending: ShearEngine,
                       protocol: Protocol = Protocol(), *, directions: tuple[int, ...] = (1, -1),
                       on_step: Callable[[dict], None] | None = None,
                       journal: str | os.PathLike | None = None) -> BendingRun:
    """Both sides of the central-force gamma_c of one network with bending rigidity.

    ``central`` (kappa = 0) and ``bending`` (kappa > 0) hold the same network at gamma = 0.
    First gamma_c of each direction s as in :func:`critical_strain` on ``central``;
    then on ``bending``, each direction from the relaxed gamma = 0 state, quasi-static shear
    through gamma_c - s Dgamma for the Dgamma of :meth:`Protocol.excess_strains` below
    |gamma_c|, descending (phase ``below``), and on through gamma_c + s Dgamma, ascending
    (phase ``above``). A step that does not converge raises ConvergenceError. ``journal``:
    file of :class:`lmpfiber.records.journal.Journal` holding both engines' states, in order; a run
    killed part-way resumes from it (the caller deletes it once the record is written).

    Table: the columns of :func:`run_sample`, with phase initial, below or above; gamma_c is
    the central-force one, excess = s (gamma - gamma_c) < 0 below and > 0 above, and K
    (mu/l0 units) is :func:`lmpfiber.physics.shear.differential_modulus` per side and direction.
    """
    kappa, mu = float(bending.kappa), float(bending.mu)
    if not kappa > 0:
        raise ParameterError("kappa", f"the bending engine needs kappa > 0, got {kappa!r} "
                                      "(central forces: run_sample)")
    if float(central.kappa) != 0:
        raise ParameterError("central", f"must be a central-force engine (kappa = 0), has "
                                        f"kappa = {central.kappa!r}")
    if bending.network != central.network:
        raise ParameterError("bending", "must hold the same network as the central engine")
    directions = tuple(_check_direction(d) for d in directions)
    log = _journal(journal, "run_bending_sample", central, protocol, directions, bending)
    first = _Runner(central, protocol, on_step, log)
    critical = _critical_strains(first, directions)
    runner = _Runner(bending, protocol, on_step, log)
    excess = protocol.excess_strains()
    _each_direction(runner, directions, lambda d: runner.sides(d, critical[d].gamma_c, excess))
    table = runner.table()
    seconds, cpu = ({"central": _seconds(first.rows, first.failures, key),
                     "bending": _seconds(runner.rows, runner.failures, key)}
                    for key in ("seconds", "cpu_seconds"))
    return BendingRun(table, critical, kappa, runner.length,
                      reduced_kappa(kappa, mu, runner.length),
                      {**seconds, "total": seconds["central"] + seconds["bending"]},
                      {**cpu, "total": cpu["central"] + cpu["bending"]})


def _seconds(rows: list[dict], failures: list[dict], key: str = "seconds") -> float:
    """Wall time (``key`` "cpu_seconds": process time) of a runner's relaxations, its failed
    ones included."""
    return float(sum(r[key] for r in rows) + sum(f[key] for f in failures))
