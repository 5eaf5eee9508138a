"""Quasi-static simple shear driven by the LAMMPS Python module.

One LAMMPS instance per :class:`LammpsShear`, reused across strain steps. Every LAMMPS command
comes from the decks in ``templates/`` (setup, deform, relax, evaluate, restore); Python only
sets the decks' variables, so the standalone ``lmp -in templates/shear.lmp`` run and this
driver run the same commands.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...physics.conventions import MU, force_floor, stress_from_pressure, strain_from_tilt
from ...errors import LammpsError, ParameterError, check_range
from ...io import write_data
from ...physics.network import Box, Network
from ..base import StepResult, check_loosen
from .library import lammps_module, new_instance
from .decks import run_deck, set_variables, template_dir
from .minimizer import Minimizer

_LOG_PATTERNS = {
    "stop": re.compile(r"Stopping criterion = (.+)"),
    "counts": re.compile(r"Iterations, force evaluations = (\d+) (\d+)"),
    "fnorm": re.compile(r"Force two-norm initial, final = (\S+) (\S+)"),
    "fmax": re.compile(r"Force max component initial, final = (\S+) (\S+)"),
}


@dataclass(frozen=True)
class LammpsState:
    """Snapshot for :meth:`LammpsShear.restore_state`: strain, LAMMPS tilt, positions."""

    gamma: float
    tilt: float
    positions: np.ndarray


#: A Newton attempt that lowers the energy by less than this fraction of it has stalled: until
#: the next attempt, a ``style`` run that reaches its rung in fewer than newton_after iterations
#: is followed by the next rung, not by an attempt. An attempt after a ``style`` run that
#: reached its rung in fewer than newton_after iterations also ends once the rest of its cap
#: would, at its recent pace, lower E by less than this fraction (``stall`` of
#: :func:`lmpfiber.solvers.newton_polish`).
_NEWTON_GAIN = 1e-3


def _next_rung(rung: float, ftol: float, fnorm: float) -> float:
    """The Newton ladder's next rung once ``rung`` is reached: 10x tighter, and on past every
    rung the state's force 2-norm ``fnorm`` already meets (exactly ``ftol`` at the end). A
    rung already met would give ``style`` nothing to do before the next, longer Newton
    attempt: W = 100 -1, a sweep state at force 7.0e-12 (ftol 3.2e-12, Newton's round-off
    floor there) took Newton attempts of 180, 540 and 1620 iterations at the rungs 1e-9 ..
    1e-11 (37 s), then FIRE 30 iterations to ftol."""
    while True:
        rung = ftol if 0.1 * rung < 1.01 * ftol else 0.1 * rung
        if rung <= ftol or fnorm > rung:
            return rung


def _fire_budget(after: int, cap: int, first: int, fire_drop: float, newton_drop: float,
                 noise: float) -> int:
    """``style``'s iterations before the next Newton attempt of cap ``cap``: newton_after while
    Newton out-descends ``style``, i.e. the last attempt lowered the energy (by
    ``newton_drop``) more than ``style``'s budgeted run before it (``fire_drop``) and more
    than the energy's round-off ``noise``; else newton_after x cap / newton_first.
    Near gamma_c Newton descends the valley FIRE crawls through and FIRE's grown budgets went
    unused: W = 100 +1, a floppy trial 1.2e-6 below gamma_c, FIRE runs of 13.5k and 40.5k
    iterations (15 s) lowered E by 0.5 % and 1.3 %, the Newton attempts around them by
    25-65 %; with this rule its FIRE time is 0.7 s against 15.7 s, its Newton iterations
    about the same (5387 against 5536; floppy in both). Where neither drop is above
    round-off FIRE keeps the grown budget: W = 100 -1, a sweep state at E = 11.8 whose
    2000-iteration Newton attempts (25 s each) left the force at 1.5e-8 while FIRE, given 500
    iterations, lowered it by 8 % (7.97e-12 -> 7.37e-12; ftol 3.2e-12)."""
    return after if newton_drop > max(fire_drop, noise) else after * cap // first


def parse_minimize_log(text: str) -> dict:
    """Stop criterion, iterations, evaluations, final force 2-norm and max of the last
    ``minimize`` in a LAMMPS log excerpt."""
    found = {k: p.findall(text) for k, p in _LOG_PATTERNS.items()}
    if not all(found.values()):
        raise LammpsError("minimize summary not found in the LAMMPS log")
    iters, evals = found["counts"][-1]
    return {"stop": found["stop"][-1].strip(), "iterations": int(iters),
            "evaluations": int(evals), "fnorm": float(found["fnorm"][-1][1]),
            "fmax": float(found["fmax"][-1][1])}


class LammpsShear:
    """A network held in LAMMPS at strain ``gamma``; implements :class:`lmpfiber.engines.base.ShearEngine`.

    network      the :class:`Network` (its positions are the undeformed state, gamma = 0)
    minimizer    :class:`Minimizer` settings used by every relaxation
    mu           bond stretching modulus (energy/length); K = mu/(2 l0) per bond
    kappa        bending rigidity along fibers (energy x length, :mod:`lmpfiber.physics.bending`);
                 0 (default) runs central forces with no angle style and no angles
    comm_cutoff  ghost-atom shell (length); default 2.5 x the longest rest length
    cmdargs      extra LAMMPS command-line arguments (e.g. ``["-echo", "screen"]``)
    """

    def __init__(self, network: Network, *, minimizer: Minimizer = Minimizer(), mu: float = MU,
                 kappa: float = 0.0, comm_cutoff: float | None = None,
                 cmdargs: list[str] | None = None):
        self.network = network
        self.minimizer = minimizer
        self.mu = mu
        self.kappa = kappa
        if minimizer.polish == "newton" and kappa > 0:
            raise ParameterError("polish", "'newton' polishes central-force networks only "
                                 "(its Hessian has no LAMMPS cosine-series bending); use "
                                 "kappa = 0 or another polish")
        self._tmp = Path(tempfile.mkdtemp(prefix="lmpfiber-"))
        self._log = self._tmp / "log.lammps"
        self._log_offset = 0
        self._gamma = 0.0
        data = self._tmp / "network.data"
        write_data(network, data, mu=mu, kappa=kappa)
        l0 = network.rest_lengths
        floor = force_floor(network, mu)
        self.ftol = minimizer.tolerance(network, mu)
        if self.ftol < floor:
            warnings.warn(f"ftol = {self.ftol:g} is below the force round-off floor "
                          f"~{floor:.1g} of this network (conventions.force_floor): minimizations "
                          "will stall at their iteration cap; raise ftol or lengthen the "
                          "shortest bonds (mikado: min_segment)", RuntimeWarning, stacklevel=2)
        self.comm_cutoff = check_range(
            "comm_cutoff", 2.5 * float(l0.max()) if comm_cutoff is None else float(comm_cutoff),
            float(l0.max()), lo_open=True)
        self._lmp = new_instance(["-log", str(self._log)] + list(cmdargs or []))
        self._set(templates=template_dir(), data=data, dim=network.dim, bending=int(kappa > 0),
                  comm_cutoff=self.comm_cutoff,
                  dt=minimizer.timestep(float(l0.min()), mu), line=minimizer.line,
                  etol=minimizer.etol, ftol=self.ftol, maxiter=minimizer.maxiter,
                  maxeval=minimizer.maxeval, min_style=minimizer.style, gamma=0.0)
        self._run("setup")
        self._tilt0 = float(self._lmp.extract_variable("tilt0"))

    # -- LAMMPS plumbing ---------------------------------------------------------------------
    def _set(self, **variables) -> None:
        set_variables(self._lmp, **variables)

    def _run(self, name: str) -> None:
        run_deck(self._lmp, name)

    def _minimize_summary(self) -> dict:
        self._lmp.flush_buffers()
        with open(self._log, encoding="utf-8", errors="replace") as f:
            f.seek(self._log_offset)
            text = f.read()
            self._log_offset = f.tell()
        return parse_minimize_log(text)

    def _minimize(self, loosen: float = 1.0) -> StepResult:
        """Relax at the current box (deck ``relax``) to ``loosen`` x ftol, polish if asked,
        read results."""
        m = self.minimizer
        ftol = self.ftol * check_loosen(loosen)
        if ftol != self.ftol:
            self._set(ftol=ftol)
        try:
            if m.polish == "newton":
                info = self._newton_minimize(ftol)
            else:
                self._run("relax")
                info = self._minimize_summary()
                if not self._converged(info, ftol) and m.polish and m.polish != m.style:
                    info = self._continue(info, m.polish)
        finally:
            if ftol != self.ftol:
                self._set(ftol=self.ftol)
        longest = float(self.network.bond_lengths(self.positions(), self.box).max())
        if longest >= self.comm_cutoff:
            raise LammpsError(f"a bond stretched to {longest:.6g}, beyond comm_cutoff = "
                              f"{self.comm_cutoff:.6g}: LAMMPS may have lost it; raise comm_cutoff")
        lmp = lammps_module()
        p = np.array(self._lmp.numpy.extract_compute("lmpf_p", lmp.LMP_STYLE_GLOBAL,
                                                     lmp.LMP_TYPE_VECTOR), dtype=float)
        return StepResult(gamma=self._gamma, energy=self._energy(),
                          stress=tuple(float(v) for v in stress_from_pressure(p)),
                          converged=self._converged(info, ftol), **info)

    def _continue(self, info: dict, style: str) -> dict:
        """Relax again with ``style`` from where the last run stopped; summary of both."""
        self._set(min_style=style)
        try:
            self._run("relax")
        finally:
            self._set(min_style=self.minimizer.style)
        more = self._minimize_summary()
        more["stop"] = f"{info['stop']}; then {style}: {more['stop']}"
        more["iterations"] += info["iterations"]
        more["evaluations"] += info["evaluations"]
        return more

    def _newton(self, counts: dict, stops: list[str], ftol: float, maxiter: int,
                stall: bool = False) -> dict:
        """One attempt of the reference Newton (at most ``maxiter`` iterations; with ``stall``
        fewer once it stalls, ``_NEWTON_GAIN``) from the current LAMMPS positions towards
        ``ftol``, then the LAMMPS re-evaluation; summary with ``counts`` (iterations,
        evaluations so far) added."""
        from ...solvers.polish import polish_bonds
        # the 2-norm target sits below ftol by the round-off gap between numpy and LAMMPS
        x, iters, evals, stop = polish_bonds(self.network, self.positions(), self.box,
                                             mu=self.mu, ftol=0.5 * ftol, maxiter=maxiter,
                                             stall=_NEWTON_GAIN if stall else None)
        self._scatter(x)
        self._run("evaluate")
        stops.append(f"newton ({iters} it): {stop}")
        return {"iterations": counts["iterations"] + iters,
                "evaluations": counts["evaluations"] + evals + 1,
                "fnorm": float(self._lmp.get_thermo("fnorm")),
                "fmax": float(self._lmp.get_thermo("fmax"))}

    def _newton_minimize(self, ftol: float) -> dict:
        """Tolerance ladder of ``style`` and Newton (:meth:`_newton`). ``style`` relaxes
        towards a rung (newton_ftol first, then tighter by decades, ending at ``ftol``) and
        Newton tries to finish from there. Each failed attempt triples the next one's
        iteration cap (newton_first, ... up to newton_maxiter), and after the first attempt
        ``style`` runs at most newton_after x cap / newton_first iterations between attempts,
        newton_after while Newton lowers the energy more than it, beyond round-off
        (:func:`_fire_budget`), so a stalled ``style`` hands back to Newton; once ``style`` or
        Newton has reached the rung it tightens past every rung the state already meets
        (:func:`_next_rung`). After an attempt that lowered the energy by less than
        ``_NEWTON_GAIN`` x E, a ``style`` run that reaches its rung in fewer than newton_after
        iterations is followed by the next rung, not by an attempt: W = 100 -1, sweep states
        near gamma_c whose attempts of 60-540 iterations (10 s) left E equal to 5 digits and
        raised the force that FIRE then took down a decade per 10-70 iterations. (Without the
        energy condition, near-threshold trials stopped on plateaus that the attempts drain:
        W = 20, a trial 2e-8 above gamma_c at sigma 1.5e-9 and E 8e-15 instead of 1.6e-10 and
        1e-16, as plain FIRE; gamma_c 1.8e-7 low.) An attempt after a ``style`` run that
        reached its rung in fewer than newton_after iterations ends once it stalls
        (``_NEWTON_GAIN``). The first run reaches newton_ftol whatever
        it costs: Newton steps from far above a minimum can land in another basin. A failed
        attempt is not wasted: near gamma_c it moves the state along the flat valley that
        ``style`` crawls through. Ends when the force 2-norm is <= ftol, maxiter iterations
        are spent, or ``style`` stops at the last rung for another reason than its iteration
        budget."""
        m = self.minimizer
        stops: list[str] = []
        info = {"iterations": 0, "evaluations": 0}
        rung = max(ftol, m.newton_ftol)
        first = min(m.newton_first, m.newton_maxiter)
        failed = 0
        fire_drop, newton_drop = 1.0, 0.0  # energy drops of the last style run and attempt
        noise = 0.0  # their round-off: n_bonds eps |E| bounds the error of a sum of bond energies
        energy = None  # E before this style run, after the last attempt (none before the first)
        stalled = False  # did the last attempt lower E by less than _NEWTON_GAIN x E?
        while True:
            last = rung <= ftol
            left = m.maxiter - info["iterations"]
            cap = min(first * 3 ** failed, m.newton_maxiter)
            # the first run reaches newton_ftol unbudgeted: Newton starts near a minimum
            budget = left if failed == 0 else min(left, _fire_budget(
                m.newton_after, cap, first, fire_drop, newton_drop, noise))
            self._set(ftol=rung, maxiter=budget)
            try:
                self._run("relax")
            finally:
                self._set(ftol=ftol, maxiter=m.maxiter)
            more = self._minimize_summary()
            stops.append(f"{m.style} to {rung:g}: {more['stop']}")
            ran = more["iterations"]
            more["iterations"] += info["iterations"]
            more["evaluations"] += info["evaluations"]
            info = more
            budget_spent = info["stop"].startswith("max iterations")
            if (info["fnorm"] <= ftol or info["iterations"] >= m.maxiter
                    or (last and not budget_spent)):
                break
            if stalled and not budget_spent and ran < m.newton_after:
                rung = _next_rung(rung, ftol, info["fnorm"])  # style is fast: no attempt
                continue
            relaxed = self._energy()
            # where style reached its rung fast, an attempt that stops lowering E ends early
            info = self._newton(info, stops, ftol, cap,
                                stall=not budget_spent and ran < m.newton_after)
            if info["fnorm"] <= ftol:
                break
            attempted = self._energy()
            stalled = relaxed - attempted < _NEWTON_GAIN * abs(relaxed)
            if energy is not None:  # the first run, unbudgeted, is not compared
                fire_drop, newton_drop = energy - relaxed, relaxed - attempted
                noise = self.network.n_bonds * np.finfo(float).eps * abs(relaxed)
            energy = attempted
            failed += 1
            if not budget_spent or info["fnorm"] <= rung:
                rung = _next_rung(rung, ftol, info["fnorm"])
        info["stop"] = "; ".join(stops)
        return info

    def _energy(self) -> float:
        """Energy of the last minimize or evaluation (energy units)."""
        return float(self._lmp.get_thermo("pe"))

    def _scatter(self, positions: np.ndarray) -> None:
        x = np.zeros((self.network.n_nodes, 3))
        x[:, : self.network.dim] = positions
        self._lmp.scatter_atoms("x", 1, 3, np.ctypeslib.as_ctypes(x.ravel()))

    def _converged(self, info: dict, ftol: float) -> bool:
        m = self.minimizer
        return info["fnorm"] <= ftol or (m.etol > 0 and info["stop"] == "energy tolerance")

    # -- ShearEngine -------------------------------------------------------------------------
    @property
    def lammps_version(self) -> int:
        """Version number of the LAMMPS library running this engine (e.g. 20250722)."""
        return int(self._lmp.version())

    @property
    def gamma(self) -> float:
        """Current simple-shear strain (unwrapped: box flips do not change it)."""
        return self._gamma

    def relax(self, loosen: float = 1.0) -> StepResult:
        return self._minimize(loosen)

    def step_to(self, gamma: float, loosen: float = 1.0) -> StepResult:
        self._set(gamma=float(gamma))
        self._run("deform")
        self._gamma = float(gamma)
        return self._minimize(loosen)

    def evaluate(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Energy, stress (Voigt, sigma = -p) and forces (N, dim) of the current configuration,
        without relaxing it (``run 0``)."""
        self._run("evaluate")
        lmp = lammps_module()
        p = np.array(self._lmp.numpy.extract_compute("lmpf_p", lmp.LMP_STYLE_GLOBAL,
                                                     lmp.LMP_TYPE_VECTOR), dtype=float)
        f = np.ctypeslib.as_array(self._lmp.gather_atoms("f", 1, 3)).reshape(-1, 3)
        return (self._energy(), stress_from_pressure(p),
                f[:, : self.network.dim].copy())

    def positions(self) -> np.ndarray:
        x = np.ctypeslib.as_array(self._lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)
        return x[:, : self.network.dim].copy()

    @property
    def box(self) -> Box:
        """The periodic box LAMMPS holds now (tilt wrapped into [-Lx/2, Lx/2] by flips)."""
        lo, hi, xy, yz, xz, *_ = self._lmp.extract_box()
        d = self.network.dim
        lengths = tuple(float(h - l) for l, h in zip(lo[:d], hi[:d]))
        return Box(lengths, (xy, 0.0, 0.0) if d == 2 else (xy, xz, yz), tuple(lo[:d]))

    def lammps_tilt(self) -> float:
        """The shear tilt LAMMPS holds now (xy in 2D, xz in 3D)."""
        return self.box.shear_tilt

    def strain_of_box(self) -> float:
        """Strain from the LAMMPS tilt, modulo one box period (a consistency check)."""
        box = self.box
        return strain_from_tilt(box.shear_tilt, self._tilt0, box.gradient_length)

    def save_state(self) -> LammpsState:
        return LammpsState(self._gamma, self.lammps_tilt(), self.positions())

    def restore_state(self, state: LammpsState) -> None:
        self._set(restore_tilt=float(state.tilt))
        self._run("restore")
        self._scatter(state.positions)
        self._gamma = state.gamma

    def close(self) -> None:
        if getattr(self, "_lmp", None) is not None:
            self._lmp.close()
            self._lmp = None
        if getattr(self, "_tmp", None) is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self) -> "LammpsShear":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        self.close()
