"""The study file (TOML): models and their parameters, sizes, seeds, directions, kappa, preset
and overrides, expanded into statepoints and their seeds (``docs/studies.md``).

::

    name = "smoke"                     # the store's default folder: runs/<name>
    description = "a two-minute study"
    preset = "fast"                    # protocol and relaxation preset (default "paper")
    directions = [1, -1]               # default both
    seeds = {start = 1, count = 3}     # or a list [1, 2, 5], or a count: 3 (seeds 1..3)
    kappa = 0.0                        # or a list; default 0 (central forces)
    mu = 1.0

    [protocol]                         # overrides of the preset's Protocol fields
    bisections = 8
    [minimizer]                        # overrides of its Minimizer fields
    ftol = 1e-12
    [minimizer.ladder]                 # and of its NewtonLadder
    first_cap = 20

    [[models]]                         # one table per model (or per set of sizes)
    model = "triangular"
    W = [8, 10]                        # a list expands: the product of all list values
    z = 3.3
    phantom = false                    # the model's options (lmpfiber generate --help)
    seeds = 10                         # seeds and kappa may be given per table

The string ``"none"`` stands for None (TOML has no null): ``z = "none"``, ``settle = "none"``.
"""

from __future__ import annotations

import itertools
import re
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Mapping

from ..errors import ParameterError, check_choice, check_integer, check_range
from ..jobs import option_defaults
from ..models import lookup
from ..protocol import PRESETS, preset
from .statepoint import Statepoint, resolved_minimizer, resolved_protocol

_TOP = {"name", "description", "preset", "directions", "seeds", "kappa", "mu", "protocol",
        "minimizer", "models"}
_PER_MODEL = {"model", "W", "z", "seeds", "kappa", "mu"}
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


@dataclass(frozen=True)
class Study:
    """A study: its name, description, and each statepoint with its seeds (in file order)."""

    name: str
    description: str
    samples: tuple[tuple[Statepoint, tuple[int, ...]], ...]
    text: str = ""

    @property
    def statepoints(self) -> list[Statepoint]:
        return [sp for sp, _ in self.samples]

    @property
    def n_samples(self) -> int:
        return sum(len(seeds) for _, seeds in self.samples)

    def tasks(self) -> list[tuple[Statepoint, int]]:
        """Every (statepoint, seed) of the study."""
        return [(sp, seed) for sp, seeds in self.samples for seed in seeds]


def _none(value: Any) -> Any:
    return None if isinstance(value, str) and value.lower() == "none" else value


def _listed(value: Any) -> list:
    return list(value) if isinstance(value, list) else [value]


def parse_seeds(value: Any, where: str) -> tuple[int, ...]:
    """``n`` (seeds 1..n), a list of seeds, or ``{start = s, count = n}``; seeds are
    distinct integers >= 0."""
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"start", "count"})
        if unknown or "count" not in value:
            raise ParameterError(where, f"a seed range is {{start = S, count = N}}, got {value}")
        start = check_integer(f"{where}.start", value.get("start", 1), 0)
        seeds = range(start, start + check_integer(f"{where}.count", value["count"], 1))
    elif isinstance(value, list):
        seeds = [check_integer(f"{where}[{i}]", s, 0) for i, s in enumerate(value)]
    else:
        seeds = range(1, check_integer(where, value, 1) + 1)
    if not seeds or len(set(seeds)) != len(seeds):
        raise ParameterError(where, f"needs distinct seeds, got {list(seeds)}")
    return tuple(seeds)


def _overrides(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ParameterError(where, f"must be a table of settings, got {value!r}")
    return {k: (_overrides(v, f"{where}.{k}") if isinstance(v, dict) else _none(v))
            for k, v in value.items()}


def _changed(given: Mapping[str, Any], base: Mapping[str, Any]) -> dict[str, Any]:
    """The entries of ``given`` that differ from ``base`` (nested tables likewise)."""
    out = {}
    for k, v in given.items():
        v = _changed(v, base.get(k, {})) if isinstance(v, dict) else v
        if v != base.get(k) and v != {}:
            out[k] = v
    return out


def _option(model: str, key: str, value: Any, where: str) -> Any:
    """A model option's value, checked against its registered type and choices."""
    options = {o.keyword: o for o in lookup(model).options}
    if key not in options:
        raise ParameterError(f"{where}.{key}", f"is not an option of {model}; its options: "
                                               f"{', '.join(sorted(options)) or 'none'}")
    option, value = options[key], _none(value)
    if option.type is None and not isinstance(value, bool):
        raise ParameterError(f"{where}.{key}", f"must be true or false, got {value!r}")
    if option.type is not None and value is not None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{where}.{key}", f"must be a number, got {value!r}")
        value = option.type(value)
        if option.choices is not None:
            check_choice(f"{where}.{key}", value, option.choices, key)
    return value


def _size(value: Any, where: str) -> int | float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(where, f"must be a number, got {value!r}")
    value = check_range(where, float(value), 0.0, lo_open=True)
    return int(value) if value.is_integer() else value


def _model_statepoints(block: dict, where: str, common: dict) -> list[Statepoint]:
    """The statepoints of one ``[[models]]`` table: the product of its list values."""
    if not isinstance(block, dict) or "model" not in block or "W" not in block:
        raise ParameterError(where, "each [[models]] table needs model = ... and W = ...")
    model = lookup(block["model"]).name
    defaults = option_defaults(model)
    axes = {"W": [_size(w, f"{where}.W") for w in _listed(block["W"])],
            "z": [None if _none(z) is None else check_range(f"{where}.z", float(z), 0.0,
                                                             lo_open=True)
                  for z in _listed(block.get("z", "none"))],
            "kappa": [check_range(f"{where}.kappa", float(k), 0.0)
                      for k in _listed(block.get("kappa", common["kappa"]))]}
    for key in sorted(set(block) - _PER_MODEL):
        axes[key] = [_option(model, key, v, where) for v in _listed(block[key])]
    mu = check_range(f"{where}.mu", float(block.get("mu", common["mu"])), 0.0, lo_open=True)
    out = []
    for values in itertools.product(*axes.values()):
        point = dict(zip(axes, values))
        options = {k: v for k, v in point.items()
                   if k not in ("W", "z", "kappa") and v != defaults.get(k)}
        out.append(Statepoint(model, point["W"], point["z"], options, point["kappa"], mu,
                              common["preset"], common["protocol"], common["minimizer"],
                              common["directions"]))
    return out


def _common(data: dict, where: str) -> dict[str, Any]:
    """The study-wide settings, overrides reduced to those that change the preset."""
    name = check_choice(f"{where}: preset", data.get("preset", "paper"), PRESETS, "preset")
    directions = tuple(_listed(data.get("directions", [1, -1])))
    if not directions or len(set(directions)) != len(directions) or not set(directions) <= {
            1, -1}:
        raise ParameterError(f"{where}: directions", f"must be [1, -1], [1] or [-1], got "
                                                     f"{list(directions)}")
    chosen = preset(name)
    protocol = _changed(_overrides(data.get("protocol", {}), "protocol"),
                        asdict(chosen.protocol))
    minimizer = _changed(_overrides(data.get("minimizer", {}), "minimizer"),
                         asdict(chosen.minimizer))
    resolved_protocol(name, protocol), resolved_minimizer(name, minimizer)  # check them
    return {"preset": name, "directions": directions, "protocol": protocol,
            "minimizer": minimizer, "kappa": data.get("kappa", 0.0),
            "mu": data.get("mu", 1.0), "seeds": data.get("seeds")}


def study_from_dict(data: dict, where: str = "study", text: str = "") -> Study:
    """A :class:`Study` from the parsed TOML ``data`` (``where``: its name in messages)."""
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise ParameterError(f"{where}: {unknown[0]}", f"is not a study setting; known: "
                                                       f"{', '.join(sorted(_TOP))}")
    name = data.get("name")
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ParameterError(f"{where}: name", f"must be a folder name (letters, digits, "
                                               f"'.', '_', '-'), got {name!r}")
    common = _common(data, where)
    blocks = data.get("models")
    if not isinstance(blocks, list) or not blocks:
        raise ParameterError(f"{where}: models", "needs at least one [[models]] table")
    found: dict[str, tuple[Statepoint, list[int]]] = {}  # by id, in file order
    for i, block in enumerate(blocks):
        at = f"{where}: models[{i}]"
        given = block.get("seeds", common["seeds"]) if isinstance(block, dict) else None
        if given is None:
            raise ParameterError(f"{at}.seeds", "give seeds, for the study or this table")
        for sp in _model_statepoints(block, at, common):
            known = found.setdefault(sp.id, (sp, []))[1]
            known += [s for s in parse_seeds(given, f"{at}.seeds") if s not in known]
    samples = tuple((sp, tuple(s)) for sp, s in found.values())
    return Study(name, str(data.get("description", "")), samples, text)


def load_study(path: str | Path) -> Study:
    """Read and check the study file ``path``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except OSError as exc:
        raise ParameterError("study", f"cannot read {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError("study", f"{path} is not valid TOML: {exc}") from None
    return study_from_dict(data, str(path), text)
