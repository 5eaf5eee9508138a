"""Quasi-static simple shear driven by the LAMMPS Python module.

One LAMMPS instance per :class:`LammpsShear`, reused across strain steps. Every LAMMPS command
comes from the decks in ``templates/`` (setup, deform, relax, evaluate, restore); Python only
sets the decks' variables, so the standalone ``lmp -in templates/shear.lmp`` run and this
driver run the same commands. With ``dump=`` the driver writes a trajectory of the states it is
asked to record (:meth:`LammpsShear.write_frame`, decks ``dump`` and ``frame``), the files of
:mod:`lmpfiber.io.trajectory_files`.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...physics.conventions import MU, force_floor, stress_from_pressure, strain_from_tilt
from ...errors import (LammpsError, LostAtomsError, MinimumImageError, ParameterError,
                       SimulationError, check_range, check_type)
from ...io import write_data
from ...io.data_codec import data_class
from ...io.trajectory_files import TrajectoryFiles
from ...physics.network import Box, Network
from ...solvers.polish import polish_bonds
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


@data_class
@dataclass(frozen=True)
class LammpsState:
    """Snapshot for :meth:`LammpsShear.restore_state`: strain, LAMMPS tilt, positions."""

    gamma: float
    tilt: float
    positions: np.ndarray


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
    dump         trajectory (``traj.lammpstrj`` or its stem ``traj``): the driver writes the
                 network's data file ``traj.data`` and, on each :meth:`write_frame`, one frame of
                 the dumps (:class:`~lmpfiber.io.trajectory_files.TrajectoryFiles`); None: none.
                 Dumping does not change the relaxations.
    """

    def __init__(self, network: Network, *, minimizer: Minimizer = Minimizer(), mu: float = MU,
                 kappa: float = 0.0, comm_cutoff: float | None = None,
                 cmdargs: list[str] | None = None, dump: str | os.PathLike | None = None):
        self._handle = None  # the LAMMPS instance; None once closed
        self._tmp = None
        self.network = check_type("network", network, Network, " (read a data file with "
                                  "lmpfiber.io.read_data, or generate one)")
        self.minimizer = check_type("minimizer", minimizer, Minimizer)
        self.mu = check_range("mu", mu, 0.0, lo_open=True)
        self.kappa = check_range("kappa", kappa, 0.0)
        if minimizer.polish == "newton" and kappa > 0:
            raise ParameterError("polish", "'newton' polishes central-force networks only "
                                 "(its Hessian has no LAMMPS cosine-series bending); use "
                                 "kappa = 0 or another polish")
        if network.n_bonds == 0:
            raise ParameterError("network", "has no bonds: there is nothing to shear")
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
        self._handle = new_instance(["-log", str(self._log)] + list(cmdargs or []))
        try:
            self._set(templates=template_dir(), data=data, dim=network.dim,
                      bending=int(kappa > 0), comm_cutoff=self.comm_cutoff,
                      dt=minimizer.timestep(float(l0.min()), mu), line=minimizer.line,
                      etol=minimizer.etol, ftol=self.ftol, maxiter=minimizer.maxiter,
                      maxeval=minimizer.maxeval, min_style=minimizer.style, gamma=0.0)
            self._run("setup")
            self._tilt0 = float(self._lmp.extract_variable("tilt0"))
            self._stale = False  # forces and thermo of another state (after restore_state)
            self.trajectory = None if dump is None else self._start_trajectory(dump)
            self.frames = 0
        except BaseException:
            self.close()
            raise

    def _start_trajectory(self, dump: str | os.PathLike) -> TrajectoryFiles:
        """The trajectory's files: the data file written, the dumps prepared (deck ``dump``)."""
        files = TrajectoryFiles.of(dump)
        files.data.parent.mkdir(parents=True, exist_ok=True)
        write_data(self.network, files.data, mu=self.mu, kappa=self.kappa)
        self._set(dump_atoms=files.atoms, dump_bonds=files.bonds, dump_frames=files.frames)
        self._run("dump")
        return files

    # -- LAMMPS plumbing ---------------------------------------------------------------------
    @property
    def _lmp(self):
        """The LAMMPS instance; a :class:`ParameterError` once the engine is closed."""
        if self._handle is None:
            raise ParameterError("engine", "this LammpsShear is closed (by close() or the end "
                                           "of its with block); create a new one")
        return self._handle

    def _set(self, **variables) -> None:
        set_variables(self._lmp, **variables)

    def _run(self, name: str) -> None:
        try:
            run_deck(self._lmp, name)
        except SimulationError as exc:
            raise exc.at(gamma=self._gamma, minimizer=self.minimizer)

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
                info = m.ladder.relax(_LadderMoves(self), ftol, m.maxiter)
            else:
                self._run("relax")
                info = self._minimize_summary()
                if not self._converged(info, ftol) and m.polish and m.polish != m.style:
                    info = self._continue(info, m.polish)
        finally:
            if ftol != self.ftol:
                self._set(ftol=self.ftol)
        box = self.box
        longest = float(self.network.bond_lengths(self.positions(), box).max())
        if longest >= self.comm_cutoff:
            raise LostAtomsError(f"a bond stretched to {longest:.6g}, beyond comm_cutoff = "
                                 f"{self.comm_cutoff:.6g}: LAMMPS may have lost it; raise "
                                 "comm_cutoff", gamma=self._gamma, minimizer=m)
        if longest >= 0.5 * box.min_width:
            raise MinimumImageError(f"a bond stretched to {longest:.6g}, half the box width "
                                    f"({box.min_width:.6g}) or more: its periodic image is "
                                    "ambiguous (minimum-image convention); use a larger "
                                    "network", gamma=self._gamma, minimizer=m)
        self._stale = False
        lmp = lammps_module()
        p = np.array(self._lmp.numpy.extract_compute("lmpf_p", lmp.LMP_STYLE_GLOBAL,
                                                     lmp.LMP_TYPE_VECTOR), dtype=float)
        try:
            return StepResult(gamma=self._gamma, energy=self._energy(),
                              stress=tuple(float(v) for v in stress_from_pressure(p)),
                              converged=self._converged(info, ftol), **info)
        except SimulationError as exc:
            raise exc.at(minimizer=m)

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
        self._stale = False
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
        self._stale = True

    def write_frame(self) -> int:
        """Append the current state to the trajectory (deck ``frame``) and return its frame
        number (from 0). After :meth:`restore_state` the forces and stress of the restored
        positions are evaluated first (``run 0``), and the positions and image flags put back
        as they were, so the state the next relaxation starts from is unchanged."""
        if self.trajectory is None:
            raise ParameterError("dump", "this engine writes no trajectory; create it with "
                                         "LammpsShear(..., dump='traj.lammpstrj')")
        if self._stale:
            x, image = self._lmp.gather_atoms("x", 1, 3), self._lmp.gather_atoms("image", 0, 3)
            self._run("evaluate")
            self._lmp.scatter_atoms("x", 1, 3, x)
            self._lmp.scatter_atoms("image", 0, 3, image)
            self._stale = False
        self._set(gamma=self._gamma)
        self._run("frame")
        self.frames += 1
        return self.frames - 1

    def close(self) -> None:
        """Close the LAMMPS instance and remove the engine's temporary folder (idempotent)."""
        if getattr(self, "_handle", None) is not None:
            self._handle.close()
            self._handle = None
        if getattr(self, "_tmp", None) is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def __enter__(self) -> "LammpsShear":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        self.close()


class _LadderMoves:
    """The LAMMPS side of the :class:`~lmpfiber.solvers.ladder.NewtonLadder`: style runs of
    the relax deck, Newton attempts on the gathered positions, LAMMPS's own re-evaluation."""

    def __init__(self, engine: LammpsShear):
        self.engine = engine
        self.style = engine.minimizer.style
        self.n_bonds = engine.network.n_bonds

    def descend(self, ftol: float, maxiter: int) -> dict:
        e, m = self.engine, self.engine.minimizer
        e._set(ftol=ftol, maxiter=maxiter)
        try:
            e._run("relax")
        finally:
            e._set(ftol=e.ftol, maxiter=m.maxiter)
        return e._minimize_summary()

    def newton(self, ftol: float, maxiter: int, stall: float | None) -> dict:
        e = self.engine
        x, iterations, evaluations, stop = polish_bonds(e.network, e.positions(), e.box,
                                                        mu=e.mu, ftol=ftol, maxiter=maxiter,
                                                        stall=stall)
        e._scatter(x)
        e._run("evaluate")
        return {"stop": stop, "iterations": iterations, "evaluations": evaluations + 1,
                "fnorm": float(e._lmp.get_thermo("fnorm")),
                "fmax": float(e._lmp.get_thermo("fmax"))}

    def energy(self) -> float:
        return self.engine._energy()
