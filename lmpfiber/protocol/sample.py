"""The protocol on one network: gamma_c of each direction, the sweeps, K_c (``docs/protocol.md``).

:func:`critical_strain` (one direction, the sweep only as far as K_c needs),
:func:`run_sample` (both directions, full sweeps) and :func:`run_bending_sample` (gamma_c from
central forces, then sweeps through it with bending). A journal (``journal=``) makes a killed
run resumable with the result of an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable

import numpy as np

from ..engines.base import ShearEngine
from ..errors import ConvergenceError, ParameterError
from ..observables import force_histogram
from ..physics.bending import reduced_kappa
from ..records.journal import Journal, fingerprint
from .config import PHASES, Protocol
from .results import BendingRun, CriticalStrain, SampleRun
from .runner import Runner
from .fold_search import refine_fold
from .search import bracket, refine
from .excess_sweep import critical_modulus, mark_excess, modulus, sides, sweep_from


def one_direction(runner: Runner, direction: int, excess: np.ndarray, enough: int | None = None
                  ) -> tuple[CriticalStrain, np.ndarray | None]:
    """Bracket, refine (or find the fold: ``search="fold"``; where the fold search does not
    converge, the bisection, with the error in ``CriticalStrain.fold``) and sweep one
    direction from the current (gamma = 0) state; the sweep stops early once ``enough`` of
    its states converged (None: all of ``excess``).
    Returns the result and the bond tensions at the first converged sweep point
    (gamma_c+)."""
    first_row = len(runner.rows)
    b = bracket(runner, direction)
    fold, search = None, runner.p.search
    if search == "fold":
        try:
            fold = refine_fold(runner, b)
        except ConvergenceError as err:  # the reference definition instead, and why
            fold, search = {"error": str(err)}, "bisection"
            runner.engine.restore_state(b.floppy)
    if search != "fold":
        refine(runner, b)
    spent = runner.rows[first_row:]
    gamma_c = b.gamma_c
    runner.engine.restore_state(b.floppy)
    sweep_start = len(runner.rows)
    at_critical, sweep_stop = sweep_from(runner, direction, gamma_c, excess, enough)
    done = runner.rows[first_row:] + [f for f in runner.failures if f["direction"] == direction]
    phases = PHASES + (("fold",) if search == "fold" else ())
    seconds, cpu_seconds = ({phase: sum(r[key] for r in done if r["phase"] == phase)
                             for phase in phases} for key in ("seconds", "cpu_seconds"))
    gam, sig = modulus(runner.rows[sweep_start:], runner.component)
    mark_excess(runner.rows[first_row:], direction, gamma_c)
    result = CriticalStrain(
        direction=direction, gamma_c=gamma_c, gamma_lo=b.lo, gamma_hi=b.hi,
        width=abs(b.hi - b.lo), K_c=critical_modulus(gam, sig),
        minimizations=sum(r["runs"] for r in spent),
        iterations=sum(r["iterations"] for r in spent), bisections=b.bisections,
        floppy_sigma_max=b.floppy_max, seconds=seconds, cpu_seconds=cpu_seconds,
        sweep_stop=sweep_stop, bisection_stop=b.stop, search=search, fold=fold)
    return result, at_critical


def _start(runner: Runner) -> Any:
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


def _each_direction(runner: Runner, directions: tuple[int, ...],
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
    runner = Runner(engine, protocol, on_step,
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


def _critical_strains(runner: Runner, directions: tuple[int, ...]) -> dict[int, CriticalStrain]:
    excess = runner.p.excess_strains()
    return _each_direction(runner, directions, lambda d: one_direction(runner, d, excess, 2)[0])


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
    runner = Runner(engine, protocol, on_step,
                     _journal(journal, "run_sample", engine, protocol, directions))
    excess = protocol.excess_strains()
    results = _each_direction(runner, directions, lambda d: one_direction(runner, d, excess))
    critical = {d: c for d, (c, _) in results.items()}
    histograms = {d: force_histogram(forces) for d, (_, forces) in results.items()
                  if forces is not None}
    return SampleRun(runner.table(), critical, histograms, runner.seconds(),
                     runner.seconds("cpu_seconds"))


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
    first = Runner(central, protocol, on_step, log)
    critical = _critical_strains(first, directions)
    runner = Runner(bending, protocol, on_step, log)
    excess = protocol.excess_strains()
    _each_direction(runner, directions, lambda d: sides(runner, d, critical[d].gamma_c, excess))
    table = runner.table()
    seconds, cpu = ({"central": first.seconds(key), "bending": runner.seconds(key)}
                    for key in ("seconds", "cpu_seconds"))
    return BendingRun(table, critical, kappa, runner.length,
                      reduced_kappa(kappa, mu, runner.length),
                      {**seconds, "total": seconds["central"] + seconds["bending"]},
                      {**cpu, "total": cpu["central"] + cpu["bending"]})
