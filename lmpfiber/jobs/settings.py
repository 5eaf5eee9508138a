"""The settings a sample record must match: a record is reused only for the settings it was
made with.

The settings of a :class:`~lmpfiber.jobs.SampleJob` are its model and every generator keyword
(defaults filled in), kappa, mu, the protocol, the minimizer and the directions. A record
holds them in its metadata (``network``, ``bending``, ``engine``, ``protocol``, ``critical``);
:func:`differences` lists where a record and a job disagree, so that an existing record of
other settings is refused rather than returned for settings nobody asked for.
"""

from __future__ import annotations

import inspect
import json
from dataclasses import asdict
from typing import Any

from ..models import lookup
from ..records import plain


def generator_keywords(model: str, params: dict[str, Any]) -> dict[str, Any]:
    """Every keyword of ``model``'s generator, ``params`` over its defaults."""
    signature = inspect.signature(lookup(model).generator).parameters
    defaults = {k: p.default for k, p in signature.items()
                if p.default is not inspect.Parameter.empty}
    return {**defaults, **params}


def job_settings(job) -> dict[str, Any]:
    """The settings of ``job`` (a SampleJob) as plain JSON data."""
    return _json({"network": {"model": job.model, **generator_keywords(job.model, job.params)},
                  "kappa": float(job.kappa), "mu": float(job.mu),
                  "protocol": asdict(job.protocol), "minimizer": asdict(job.minimizer),
                  "directions": sorted(f"{d:+d}" for d in job.directions)})


def recorded_settings(metadata: dict[str, Any], like: dict[str, Any]) -> dict[str, Any]:
    """The settings a record's ``metadata`` was made with, in the layout of ``like`` (a
    :func:`job_settings`); a generator keyword the record does not name is its default."""
    network = metadata.get("network", {})
    engine = metadata.get("engine", {})
    return {"network": {k: network.get(k, v) for k, v in like["network"].items()},
            "kappa": float(metadata.get("bending", {}).get("kappa", 0.0)),
            "mu": engine.get("mu"), "protocol": metadata.get("protocol"),
            "minimizer": engine.get("minimizer"),
            "directions": sorted(metadata.get("critical", {}))}


def differences(recorded: Any, asked: Any, where: str = "") -> list[str]:
    """'key: recorded X, asked Y' for every leaf where the two settings differ."""
    if isinstance(recorded, dict) and isinstance(asked, dict):
        return [line for key in sorted(set(recorded) | set(asked))
                for line in differences(recorded.get(key), asked.get(key),
                                        f"{where}.{key}" if where else key)]
    if recorded == asked:
        return []
    return [f"{where}: recorded {recorded!r}, asked {asked!r}"]


def _json(value: Any) -> Any:
    return json.loads(json.dumps(plain(value)))
