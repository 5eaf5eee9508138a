"""One sample, assembled: generate -> gamma_c both ways -> sweep -> record.

:class:`SampleJob` is the only place a sample is put together from its parts; the command line
(``lmpfiber sample``), the benchmarks and the study runner all run it.
"""

from __future__ import annotations

import logging
import os
import time
from contextlib import ExitStack
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import pandas as pd

from ..engines.lammps import LammpsShear, Minimizer
from ..errors import (DataFileError, ParameterError, SettingsMismatchError, check_integer,
                      check_range)
from ..models import generate, lookup
from ..models.percolation import check_shear_spanning
from ..physics.network import Network
from ..protocol import BendingRun, Protocol, SampleRun, preset, run_bending_sample, run_sample
from ..records import read_journal, read_record, write_record
from .frames import SampleFrames, relative_entry
from .metadata import bending_metadata, job_provenance, option_defaults, sample_metadata
from .settings import differences, job_settings, recorded_settings

_log = logging.getLogger("lmpfiber")


@dataclass(frozen=True)
class SampleResult:
    """A finished sample: its table and metadata (as written to its record) and the run."""

    table: pd.DataFrame
    metadata: dict[str, Any]
    run: SampleRun | BendingRun


@dataclass(frozen=True)
class SampleJob:
    """One sample of a registered network model: generate, gamma_c both ways, sweep, record.

    Parameters
    ----------
    model : str
        Model name (:data:`lmpfiber.models.MODELS`).
    params : mapping
        Generator keywords: W, seed, z and the model's options (e.g. ``phantom``).
    kappa : float
        Bending rigidity along fibers (energy x length), >= 0; > 0: gamma_c from central
        forces, then sweeps below and above it with bending (FIRE polish: the Newton ladder
        is central-force only).
    mu : float
        Bond stretching modulus (energy / length), > 0.
    protocol : Protocol
        The protocol (default: the ``paper`` preset's).
    minimizer : Minimizer
        The central-force relaxation (default: the ``paper`` preset's).
    directions : tuple of int
        Shear directions, +1 and/or -1.
    """

    model: str
    params: Mapping[str, Any]
    kappa: float = 0.0
    mu: float = 1.0
    protocol: Protocol = field(default_factory=lambda: preset("paper").protocol)
    minimizer: Minimizer = field(default_factory=lambda: preset("paper").minimizer)
    directions: tuple[int, ...] = (1, -1)

    def __post_init__(self):
        lookup(self.model)  # a known model
        for key in ("W", "seed"):
            if key not in self.params:
                raise ParameterError(key, f"a sample needs the generator keyword {key!r}")
        check_range("kappa", float(self.kappa), 0.0)
        check_range("mu", float(self.mu), 0.0, float("inf"), lo_open=True, hi_open=True)
        object.__setattr__(self, "params", {"z": None, **self.params})

    @classmethod
    def from_preset(cls, model_name: str, *, preset_name: str = "paper", kappa: float = 0.0,
                    mu: float = 1.0, **params) -> "SampleJob":
        """A job with the protocol and relaxation of a named preset, e.g.
        ``SampleJob.from_preset("triangular", W=20, z=3.3, seed=1)``."""
        chosen = preset(preset_name)
        return cls(model_name, params, kappa, mu, chosen.protocol, chosen.minimizer)

    @property
    def stem(self) -> str:
        """Record name, e.g. ``triangular_W20_z3.3_seed3`` (+ ``_phantomTrue``, ``_kappa1e-05``)."""
        p = self.params
        z = "full" if p["z"] is None else f"{p['z']:g}"
        extra = "".join(f"_{k}{v}" for k, v in p.items() if k not in ("W", "z", "seed"))
        bending = f"_kappa{self.kappa:g}" if self.kappa else ""
        return f"{self.model}_W{p['W']}_z{z}_seed{p['seed']}{extra}{bending}"

    def network(self) -> Network:
        """The sample's network (generated anew: generators are pure)."""
        return generate(self.model, **self.params)

    def run(self, *, journal: str | os.PathLike | None = None,
            on_step: Callable[[dict], None] | None = None,
            dump: str | os.PathLike | None = None, dump_every: int = 1) -> SampleResult:
        """Generate the network and run the protocol on it (``journal``: resume file); the
        metadata's ``provenance`` says where and at what cost (:func:`job_provenance`).

        ``dump``: write a trajectory (``traj.lammpstrj`` or its stem) of the states of
        :mod:`lmpfiber.jobs.frames`, every ``dump_every``-th; the metadata's ``trajectory``
        names its files and the table row of each frame. Dumping does not change the run."""
        check_integer("dump_every", dump_every, 1)
        t0, c0 = time.perf_counter(), time.process_time()
        net = self.network()
        generated = time.process_time() - c0
        check_shear_spanning(net)  # before any LAMMPS instance starts
        engine: dict[str, Any] = {"name": "lammps", "mu": self.mu,
                                  "minimizer": asdict(self.minimizer)}
        with ExitStack() as stack:
            bend = None
            if self.kappa:
                bend_min = (replace(self.minimizer, polish="fire")
                            if self.minimizer.polish == "newton" else self.minimizer)
                bend = stack.enter_context(LammpsShear(net, minimizer=bend_min, mu=self.mu,
                                                       kappa=self.kappa, dump=dump))
                engine["bending_minimizer"] = asdict(bend_min)
            sim = stack.enter_context(LammpsShear(net, minimizer=self.minimizer, mu=self.mu,
                                                  dump=None if self.kappa else dump))
            engine["lammps_version"] = sim.lammps_version
            engine["ftol"] = sim.ftol  # the tolerance used (ftol None: the default)
            frames = None if dump is None else SampleFrames(
                bend or sim, dump_every, bending=bool(self.kappa), on_step=on_step)
            kwargs = dict(directions=self.directions, journal=journal,
                          on_step=on_step if frames is None else frames)
            run = (run_bending_sample(sim, bend, self.protocol, **kwargs) if bend is not None
                   else run_sample(sim, self.protocol, **kwargs))
        make = bending_metadata if self.kappa else sample_metadata
        model = {"model": self.model, **option_defaults(self.model), **self.params}
        meta = make(run, network=net, model=model,
                    protocol=self.protocol, engine=engine)
        meta["provenance"] = job_provenance(run.table, cpu_seconds=time.process_time() - c0,
                                            wall_seconds=time.perf_counter() - t0,
                                            generate_cpu_seconds=generated)
        if frames is not None:
            meta["trajectory"] = frames.entry()
        return SampleResult(run.table, meta, run)

    def recorded(self, path: str | os.PathLike) -> bool:
        """Is ``path`` an intact record of this job's settings? False if there is none (a
        damaged one is reported and redone); a record of other settings is a
        :class:`~lmpfiber.errors.SettingsMismatchError` listing the differences."""
        path = Path(path)
        if not path.exists():
            return False
        try:
            metadata = read_record(path).metadata
        except DataFileError as exc:
            _log.warning("%s; running the sample again", exc)
            return False
        asked = job_settings(self)
        changed = differences(recorded_settings(metadata, asked), asked)
        if changed:
            raise SettingsMismatchError(
                "output", f"{path} is a record of other settings ({'; '.join(changed)}): give "
                          "another output folder, or --force (force=True) to redo it with "
                          "these", value=str(path))
        return True

    def write(self, folder: str | os.PathLike, *, force: bool = False,
              on_step: Callable[[dict], None] | None = None,
              dump: str | os.PathLike | None = None, dump_every: int = 1
              ) -> tuple[Path, SampleResult | None]:
        """Run the sample into its record ``folder/<stem>.json`` (resuming from
        ``<stem>.journal`` if a run was killed); an intact record is kept (result None)
        unless ``force``; a record of other settings is refused (:meth:`recorded`).
        ``dump``, ``dump_every``: as :meth:`run` (the record names the trajectory's files
        relative to its folder). Returns the record's path and the result."""
        folder = Path(folder)
        path, journal = folder / f"{self.stem}.json", folder / f"{self.stem}.journal"
        if not force and self.recorded(path):
            journal.unlink(missing_ok=True)  # left by a kill between record and clean-up
            return path, None
        if force:
            journal.unlink(missing_ok=True)
        elif journal.exists():
            read_journal(journal)  # a damaged or foreign journal refused before any computing
        result = self.run(journal=journal, on_step=on_step, dump=dump,
                          dump_every=dump_every)  # the journal makes the folder
        meta = result.metadata
        if "trajectory" in meta:
            meta = {**meta, "trajectory": relative_entry(meta["trajectory"], folder)}
        write_record(path, result.table, meta)
        journal.unlink(missing_ok=True)
        return path, result
