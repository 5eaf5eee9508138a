"""The metadata of a sample record: network, protocol, engine, results, versions, cost."""

from __future__ import annotations

import platform
from dataclasses import asdict
from importlib import metadata
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from ..physics.network import Network
from ..protocol import PHASES, BendingRun, CriticalStrain, Protocol, SampleRun
from ..provenance import code_digest


def _network_entry(network: Network, model: dict[str, Any]) -> dict[str, Any]:
    """Generator arguments (``z``: the target, None if undiluted) and the measured network."""
    return {**model, "n_nodes": network.n_nodes, "n_bonds": network.n_bonds,
            "z_network": network.z, "z_crosslinks": network.z_crosslinks, "dim": network.dim,
            "box": list(network.box.lengths)}


def _versions() -> dict[str, str]:
    return {"lmpfiber": __version__, "lmpfiber_code": code_digest(),
            "python": platform.python_version(),
            "numpy": np.__version__, "pandas": pd.__version__,
            # the Newton polish's linear algebra
            "scipy": metadata.version("scipy"), "qdldl": metadata.version("qdldl")}


def _critical_entry(critical: dict[int, CriticalStrain]) -> dict[str, dict[str, Any]]:
    return {f"{d:+d}": c.as_dict() for d, c in critical.items()}


def sample_metadata(run: SampleRun, *, network: Network, model: dict[str, Any],
                    protocol: Protocol, engine: dict[str, Any]) -> dict[str, Any]:
    """Metadata of one sample: network (``model``: name and generator arguments incl. seed),
    protocol and engine settings (``engine``: name, minimizer, versions), per-direction gamma_c,
    bracket, K_c, cost and force histogram at gamma_c+, versions, wall and CPU time (s)."""
    hist = {f"{d:+d}": {"edges": e, "density": p} for d, (e, p) in run.histograms.items()}
    seconds, cpu = ({phase: sum(getattr(c, key)[phase] for c in run.critical.values())
                     for phase in PHASES} for key in ("seconds", "cpu_seconds"))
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
