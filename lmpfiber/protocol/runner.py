"""One engine driven through the protocol: relax, retry, classify, observe, record.

Works with any :class:`lmpfiber.engines.base.ShearEngine` (LAMMPS or the scipy reference).
A relaxed state is rigid when |sigma_s| >= ``threshold``, with sigma_s the driven shear stress
(sigma_xy in 2D, sigma_xz in 3D; energy/length^dim). Only converged minimizations are
classified: a step that stops short of the engine's force tolerance is continued with up to
``retries`` further ``relax()`` calls from where it stopped; if it still has not converged,
:class:`~lmpfiber.errors.ConvergenceError` is raised, so the residue of an unfinished
minimization is never taken for rigidity or floppiness. Every relaxed state becomes one table
row with the columns of the registered observables (:mod:`lmpfiber.observables.registry`),
and, with a journal, one journal entry (:mod:`lmpfiber.records.journal`).
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
import pandas as pd

from ..engines.base import ShearEngine, StepResult
from ..errors import ConvergenceError, ParameterError, SettingsMismatchError, check_type
from ..models.percolation import check_shear_spanning
from ..observables import RelaxedState, bond_tensions, observe
from ..physics.conventions import force_floor, shear_component
from ..provenance import code_digest
from ..records.journal import UNRECORDED, Journal
from ..solvers.settle import settle
from .config import Protocol

#: What the runner uses of an engine (:class:`~lmpfiber.engines.base.ShearEngine`).
ENGINE_API = ("network", "mu", "gamma", "box", "relax", "step_to", "positions", "save_state",
              "restore_state")


class Runner:
    """``engine`` driven through ``protocol``: its relaxed states (``rows``), failed steps
    (``failures``, with their seconds) and the bond tensions of the last state (``forces``)."""

    def __init__(self, engine: ShearEngine, protocol: Protocol,
                 on_step: Callable[[dict], None] | None, journal: Journal | None = None):
        missing = [a for a in ENGINE_API if not hasattr(engine, a)]
        if missing:
            raise ParameterError("engine", f"must be a shear engine (LammpsShear or "
                                 f"ReferenceShear), got {type(engine).__name__} without "
                                 f"{', '.join(missing)}", value=engine)
        check_shear_spanning(engine.network)
        self.engine = engine
        self.p = check_type("protocol", protocol, Protocol, " (lmpfiber.protocol.Protocol, "
                                                            "e.g. preset('paper').protocol)")
        self.on_step = on_step
        self.journal = journal
        self.network = engine.network
        self.mu = float(engine.mu)
        self.component = shear_component(self.network.dim)
        self.length = float(self.network.rest_lengths.mean())
        self.rows: list[dict] = []
        self.failures: list[dict] = []
        self.forces: np.ndarray | None = None

    def sigma(self, step: StepResult) -> float:
        """The driven shear stress sigma_s of a step (energy/length^dim)."""
        return step.sigma(self.component)

    def relaxed(self, gamma: float | None, phase: str, direction: int, *,
                settle: bool = False, resolved: bool = False) -> tuple[StepResult, bool]:
        """Shear to ``gamma`` (None: stay) and relax; retry; record a row; return (step, rigid).
        ``settle``: a trial, which may be declared rigid once its stress has settled.
        ``resolved``: a sweep state, kept unconverged (no retries) when its stress is
        resolved (:meth:`resolved`) and the protocol's ``keep_resolved`` is on."""
        if self.journal is not None and self.journal.replay:
            return self._replayed(gamma, phase, direction)
        t0, c0 = time.perf_counter(), time.process_time()
        resolved = resolved and self.p.keep_resolved
        start, start_gamma = self.engine.positions(), self.engine.gamma
        (step, settled), runs = self._relax(gamma, direction, settle, resolved)
        if not step.converged and not (resolved and self.resolved(step, direction)):
            self._fail(step, phase, direction, runs, t0, c0)
        rigid = abs(self.sigma(step)) >= self.p.threshold
        pos, box = self.engine.positions(), self.engine.box
        self.forces = bond_tensions(self.network, pos, box, self.mu)
        state = RelaxedState(self.network, pos, box, self.mu, self.forces, start,
                             step.gamma - start_gamma, rigid, self.length, self.p.psi_tol)
        row = {"direction": direction, "phase": phase, **step.as_row(), "rigid": rigid,
               "runs": runs, "settled": settled, **observe(state),
               "seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
               "code": code_digest()}
        if self.journal is not None:
            self.journal.append({"step": step, "rigid": rigid, "row": row,
                                 "forces": self.forces, "state": self.engine.save_state()})
        self._record(row)
        return step, rigid

    def _relax(self, gamma: float | None, direction: int, settle_trial: bool, resolved: bool
               ) -> tuple[tuple[StepResult, bool], int]:
        """((step, settled), relaxations run): the settled-rigidity ladder for a trial when
        the protocol settles, then, unless settled, the relaxation and its retries."""
        step, settled, runs = None, False, 0
        if settle_trial and self.p.settle is not None:
            step, settled, runs = self._settle(gamma, direction)
            gamma = None
        if not settled:
            more = self.engine.relax() if gamma is None else self.engine.step_to(gamma)
            step = more if step is None else step.followed_by(more)
            runs += 1
            for _ in range(self.p.retries):
                if step.converged or (resolved and self.resolved(step, direction)):
                    break
                step = step.followed_by(self.engine.relax(), "relax again")
                runs += 1
        return (step, settled), runs

    def _settle(self, gamma: float | None, direction: int) -> tuple[StepResult, bool, int]:
        """:func:`lmpfiber.solvers.settle.settle` from the current state, sheared to
        ``gamma`` first unless None."""
        first = [gamma is not None]

        def relax(loosen: float) -> StepResult:
            if first[0]:
                first[0] = False
                return self.engine.step_to(gamma, loosen)
            return self.engine.relax(loosen)

        return settle(relax, rungs=self.p.settle_rungs, factor=self.p.settle,
                      threshold=self.p.threshold, sigma=self.sigma,
                      resolved=lambda step: self.resolved(step, direction))

    def resolved(self, step: StepResult, direction: int) -> bool:
        """Is the stress of an unconverged state resolved: the shear's sign and
        s sigma_s >= threshold + settle_margin f / l^(dim-1), far above what minimizer
        residue can carry (f the force 2-norm, l the mean rest length)?"""
        margin = self.p.settle_margin / self.length ** (self.network.dim - 1)
        return direction * self.sigma(step) >= self.p.threshold + margin * step.fnorm

    def _fail(self, step: StepResult, phase: str, direction: int, runs: int, t0: float,
              c0: float) -> None:
        """Record (and journal) a step that did not converge; raise ConvergenceError."""
        floor = force_floor(self.network, self.mu)
        failure = {"phase": phase, "direction": direction, "gamma": step.gamma,
                   "seconds": time.perf_counter() - t0,
                   "cpu_seconds": time.process_time() - c0, "error": (
            f"minimization at gamma = {step.gamma:.17g} ({phase}) not converged after "
            f"{runs} runs: stop '{step.stop}', fnorm {step.fnorm:.3g}, fmax {step.fmax:.3g}, "
            f"{step.iterations} iterations; raise the engine's iteration cap, or, if fnorm "
            f"is near the force 2-norm round-off floor ~{floor:.1g} of this network, its force "
            f"tolerance (or lengthen its shortest bonds)")}
        if self.journal is not None:
            self.journal.append({"failure": failure})
        self.failures.append(failure)
        raise ConvergenceError(failure["error"], gamma=step.gamma, step=step,
                               minimizer=getattr(self.engine, "minimizer", None))

    def _record(self, row: dict) -> None:
        self.rows.append(row)
        if self.on_step is not None:
            self.on_step(row)

    def _replayed(self, gamma: float | None, phase: str, direction: int
                  ) -> tuple[StepResult, bool]:
        """:meth:`relaxed` answered by the journal's next entry: its engine state restored, its
        row recorded, no relaxation; or its failure raised again."""
        entry = self.journal.replay.popleft()
        row = entry.get("failure") or entry["row"]
        row = {**row, "cpu_seconds": row.get("cpu_seconds", float("nan"))}  # older journals
        if (row["phase"], row["direction"]) != (phase, direction) or (
                gamma is not None and not np.isclose(row["gamma"], gamma, rtol=1e-12, atol=0)):
            raise SettingsMismatchError("journal", f"{self.journal.path}: after {len(self.rows)} "
                                 f"states it holds {row['phase']} at gamma = {row['gamma']!r}, "
                                 f"this run asks for {phase} at gamma = {gamma!r}")
        if "failure" in entry:
            self.failures.append(row)
            raise ConvergenceError(row["error"], gamma=row["gamma"],
                                   minimizer=getattr(self.engine, "minimizer", None))
        self.engine.restore_state(entry["state"])
        self.forces = entry["forces"]
        row["code"] = entry.get("code", UNRECORDED)
        self._record(row)
        return entry["step"], entry["rigid"]

    def seconds(self, key: str = "seconds") -> float:
        """Wall time (``key`` "cpu_seconds": process time) of the relaxations, the failed
        ones included."""
        return float(sum(r[key] for r in self.rows) + sum(f[key] for f in self.failures))

    def table(self) -> pd.DataFrame:
        """The rows as a table, the identifying columns first."""
        table = pd.DataFrame(self.rows)
        front = ["direction", "phase", "gamma", "gamma_c", "excess", "energy"]
        rest = [c for c in table.columns if c not in front]
        return table[[c for c in front if c in table] + rest]
