"""A statepoint: everything that defines a sample but its seed, with a stable id.

The id is the first 16 hex digits of the SHA-256 of the statepoint's canonical JSON (sorted
keys, no blanks), as declared: model, W, z, the model's options that differ from the
generator's defaults, kappa, mu, the preset and the protocol and minimizer overrides that
differ from it, the directions. Declared values equal to their defaults are dropped when the
study file is read, so ``phantom = false`` and no ``phantom`` name one statepoint.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Mapping

from ..engines.lammps.minimizer import Minimizer
from ..errors import ParameterError
from ..jobs import SampleJob
from ..protocol import Protocol, preset
from ..solvers.ladder import NewtonLadder


def _plain(value: Any) -> Any:
    """A JSON round trip of ``value`` (tuples become lists, as in a statepoint file)."""
    return json.loads(json.dumps(value))


def resolved_protocol(preset_name: str, overrides: Mapping[str, Any]) -> Protocol:
    """The preset's protocol with ``overrides`` (Protocol fields); a :class:`ParameterError`
    names an unknown field and lists the known ones."""
    base = preset(preset_name).protocol
    known = set(asdict(base))
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ParameterError(f"protocol.{unknown[0]}", f"is not a protocol setting; known: "
                                                       f"{', '.join(sorted(known))}")
    return replace(base, **overrides)


def resolved_minimizer(preset_name: str, overrides: Mapping[str, Any]) -> Minimizer:
    """The preset's minimizer with ``overrides`` (Minimizer fields; ``ladder``: a table of
    NewtonLadder fields)."""
    base = preset(preset_name).minimizer
    over = dict(overrides)
    ladder = dict(over.pop("ladder", {}))
    for name, given, known in (("minimizer", over, set(asdict(base)) - {"ladder"}),
                               ("minimizer.ladder", ladder, set(asdict(base.ladder)))):
        unknown = sorted(set(given) - known)
        if unknown:
            raise ParameterError(f"{name}.{unknown[0]}", f"is not a setting of {name}; "
                                                         f"known: {', '.join(sorted(known))}")
    return replace(base, **over, ladder=NewtonLadder(**{**asdict(base.ladder), **ladder}))


@dataclass(frozen=True)
class Statepoint:
    """One statepoint of a study (module docstring); its samples differ by seed only.

    model       registered model name
    W           system size (the generator's ``W``)
    z           target connectivity, None for the undiluted network
    options     the model's other generator keywords that differ from their defaults
    kappa       bending rigidity (energy x length), 0: central forces
    mu          bond stretching modulus (energy / length)
    preset      protocol and relaxation preset (``paper``, ``fast``)
    protocol    overrides of the preset's Protocol fields
    minimizer   overrides of the preset's Minimizer fields (``ladder``: NewtonLadder fields)
    directions  shear directions (+1 and/or -1)
    """

    model: str
    W: int | float
    z: float | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
    kappa: float = 0.0
    mu: float = 1.0
    preset: str = "paper"
    protocol: Mapping[str, Any] = field(default_factory=dict)
    minimizer: Mapping[str, Any] = field(default_factory=dict)
    directions: tuple[int, ...] = (1, -1)

    def as_dict(self) -> dict[str, Any]:
        """The statepoint as JSON-ready data (what its ``statepoint.json`` holds)."""
        return _plain({"model": self.model, "W": self.W, "z": self.z,
                       "options": dict(sorted(self.options.items())), "kappa": self.kappa,
                       "mu": self.mu, "preset": self.preset, "protocol": dict(self.protocol),
                       "minimizer": dict(self.minimizer), "directions": list(self.directions)})

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Statepoint":
        """The inverse of :meth:`as_dict`."""
        return cls(**{**data, "directions": tuple(data["directions"])})

    @property
    def id(self) -> str:
        """First 16 hex digits of the SHA-256 of the canonical JSON of :meth:`as_dict`."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        """Short human-readable name, e.g. ``triangular W=20 z=3.3 (paper)``."""
        extra = "".join(f" {k}={v}" for k, v in sorted(self.options.items()))
        z = "" if self.z is None else f" z={self.z:g}"
        bend = f" kappa={self.kappa:g}" if self.kappa else ""
        changed = "+" if self.protocol or self.minimizer else ""
        return f"{self.model} W={self.W:g}{z}{extra}{bend} ({self.preset}{changed})"

    def settings(self) -> dict[str, Any]:
        """The resolved protocol and minimizer (every field), as JSON-ready data."""
        return _plain({"protocol": asdict(resolved_protocol(self.preset, self.protocol)),
                       "minimizer": asdict(resolved_minimizer(self.preset, self.minimizer))})

    def job(self, seed: int) -> SampleJob:
        """The :class:`~lmpfiber.jobs.SampleJob` of sample ``seed``."""
        params = {"W": self.W, "z": self.z, "seed": int(seed), **self.options}
        return SampleJob(self.model, params, kappa=self.kappa, mu=self.mu,
                         protocol=resolved_protocol(self.preset, self.protocol),
                         minimizer=resolved_minimizer(self.preset, self.minimizer),
                         directions=self.directions)
