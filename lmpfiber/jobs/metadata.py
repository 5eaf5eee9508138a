"""The metadata of a sample record: network, protocol, engine, results, versions, cost."""

from __future__ import annotations

import os
import platform
import socket
from dataclasses import asdict
from importlib import metadata
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from ..models import lookup
from ..physics.network import Network
from ..protocol import PHASES, BendingRun, CriticalStrain, Protocol, SampleRun
from ..provenance import code_digest
from .settings import generator_keywords


def _network_entry(network: Network, model: dict[str, Any]) -> dict[str, Any]:
    """Generator arguments (``z``: the target, None if undiluted) and the measured network."""
    return {**model, "n_nodes": network.n_nodes, "n_bonds": network.n_bonds,
            "z_network": network.z, "z_crosslinks": network.z_crosslinks, "dim": network.dim,
            "box": list(network.box.lengths), "length_density": network.length_density}


def option_defaults(model: str) -> dict[str, Any]:
    """The default value of each registered option of ``model`` (its generator's keyword
    defaults), so that a record names every option, given or not."""
    defaults = generator_keywords(model, {})
    return {o.keyword: defaults[o.keyword] for o in lookup(model).options
            if o.keyword in defaults}


def _versions() -> dict[str, str]:
    return {"lmpfiber": __version__, "lmpfiber_code": code_digest(),
            "python": platform.python_version(),
            "numpy": np.__version__, "pandas": pd.__version__,
            # the Newton polish's linear algebra
            "scipy": metadata.version("scipy"), "qdldl": metadata.version("qdldl"),
            "pyarrow": metadata.version("pyarrow")}


def _critical_entry(critical: dict[int, CriticalStrain]) -> dict[str, dict[str, Any]]:
    return {f"{d:+d}": c.as_dict() for d, c in critical.items()}


def sample_metadata(run: SampleRun, *, network: Network, model: dict[str, Any],
                    protocol: Protocol, engine: dict[str, Any]) -> dict[str, Any]:
    """Metadata of one sample: network (``model``: name and generator arguments incl. seed),
    protocol and engine settings (``engine``: name, minimizer, versions), per-direction gamma_c,
    bracket, K_c, cost and force histogram at gamma_c+, versions, wall and CPU time (s) per
    phase (with ``fold``, the fold search's rows, where a direction used it)."""
    hist = {f"{d:+d}": {"edges": e, "density": p} for d, (e, p) in run.histograms.items()}
    phases = PHASES + tuple(p for p in ("fold",) if any(p in c.cpu_seconds
                                                        for c in run.critical.values()))
    seconds, cpu = ({phase: sum(getattr(c, key).get(phase, 0.0) for c in run.critical.values())
                     for phase in phases} for key in ("seconds", "cpu_seconds"))
    return {
        "network": _network_entry(network, model),
        "protocol": asdict(protocol),
        "engine": engine,
        "critical": _critical_entry(run.critical),
        "K_c_mean": float(np.mean([c.K_c for c in run.critical.values()])),
        "force_histogram_at_gamma_c": hist,
        "versions": _versions(),
        "wall_time": {"total": run.seconds, **seconds},
        "cpu_time": {"total": run.cpu_seconds, **cpu},
    }


def bending_metadata(run: BendingRun, *, network: Network, model: dict[str, Any],
                     protocol: Protocol, engine: dict[str, Any]) -> dict[str, Any]:
    """Metadata of one bending sample (:func:`lmpfiber.protocol.run_bending_sample`): network,
    protocol and engine as :func:`sample_metadata`; ``bending``: kappa (energy x length),
    kappa_reduced = kappa / (mu l0^2) and l0 (mean rest length); ``critical``: the
    central-force gamma_c, bracket and K_c per direction the sweeps are centred on; versions
    and wall and CPU time (s: central, bending, total)."""
    return {
        "network": _network_entry(network, model),
        "protocol": asdict(protocol),
        "engine": engine,
        "bending": {"kappa": run.kappa, "kappa_reduced": run.kappa_reduced, "l0": run.l0},
        "critical": _critical_entry(run.critical),
        "versions": _versions(),
        "wall_time": run.seconds,
        "cpu_time": run.cpu_seconds,
    }


def job_provenance(table: pd.DataFrame, *, cpu_seconds: float, wall_seconds: float,
                   generate_cpu_seconds: float) -> dict[str, Any]:
    """Where and at what cost a sample ran: ``host`` (host name), ``platform``, ``pid``,
    ``load_average`` (the host's 1-minute load average at the end: CPU times measured on a
    crowded machine run long); ``cpu_seconds`` and ``wall_seconds`` of this run of the job
    (s: generation, relaxations, observables; a run resumed from a journal counts from where
    it resumed), ``generate_cpu_seconds`` (the network's generation) and ``iterations`` (the
    minimizer iterations of the table's states)."""
    return {"host": socket.gethostname(), "platform": platform.platform(), "pid": os.getpid(),
            "load_average": os.getloadavg()[0],
            "cpu_seconds": cpu_seconds, "wall_seconds": wall_seconds,
            "generate_cpu_seconds": generate_cpu_seconds,
            "iterations": int(table["iterations"].sum()) if "iterations" in table else 0}
