"""The model registry: each network model registers its generator and its options once.

A model module decorates its generator with :func:`register`, naming the generator's
model-specific keywords as :class:`Option` entries; the command line builds its options from
the registry, so a new model touches one file (``docs/howto-add-model.md``). Every
registered generator checks its keywords, its seed and (given an estimate) the memory it needs
before it starts, and warns of a diluted network that does not span its box
(:mod:`.percolation`).
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass
from typing import Any, Callable

from ..errors import ParameterError, check_choice, check_seed
from ..physics.network import Network
from .memory import check_memory
from .percolation import warn_unless_spanning


@dataclass(frozen=True)
class Option:
    """A model-specific generator keyword and its command-line flag.

    keyword  the generator's keyword argument (e.g. ``"density"``)
    help     one line for ``--help``
    type     parser of the flag's value (``float``, ``int``); None: a switch
    flag     the flag; default ``--`` + keyword with ``-`` for ``_``
    invert   a switch that sets the keyword to False (``--no-cut`` -> ``cut=False``)
    choices  allowed values, or None
    """

    keyword: str
    help: str
    type: Callable[[str], Any] | None = float
    flag: str | None = None
    invert: bool = False
    choices: tuple | None = None

    @property
    def cli_flag(self) -> str:
        return self.flag or "--" + self.keyword.replace("_", "-")

    @property
    def dest(self) -> str:
        """argparse destination of the flag."""
        return self.cli_flag[2:].replace("-", "_")


#: The dilution-order switch of every diluted model (:func:`.dilution.dilute`).
PRUNE_AFTER = Option("prune_after", "cut bonds until z, then prune dangling bonds (the paper's "
                                    "order; the final z lies above the target)", None)


@dataclass(frozen=True)
class Model:
    """A registered network model: its name, generator, model-specific options and memory
    estimate (``memory(params)``: bytes the generator needs for its keywords, or None)."""

    name: str
    generator: Callable[..., Network]
    options: tuple[Option, ...] = ()
    summary: str = ""
    memory: Callable[[dict[str, Any]], float] | None = None


#: Every registered model, by name.
MODELS: dict[str, Model] = {}


def register(name: str, *options: Option, summary: str = "",
             memory: Callable[[dict[str, Any]], float] | None = None
             ) -> Callable[[Callable[..., Network]], Callable[..., Network]]:
    """Decorator registering a generator ``f(*, W, seed, ...) -> Network`` as model ``name``
    with its model-specific ``options``; ``memory(params)`` estimates the bytes it needs.

    The decorator returns the generator wrapped in the checks every model shares
    (:func:`checked_generator`), so a direct call and :func:`generate` are checked alike."""
    def add(generator: Callable[..., Network]) -> Callable[..., Network]:
        if name in MODELS:
            raise ParameterError("name", f"model {name!r} is registered already")
        checked = checked_generator(name, generator, memory)
        MODELS[name] = Model(name, checked, tuple(options), summary, memory)
        return checked
    return add


def checked_generator(name: str, generator: Callable[..., Network],
                      memory: Callable[[dict[str, Any]], float] | None
                      ) -> Callable[..., Network]:
    """``generator`` behind the checks of every model: keywords it does not take, missing
    required ones, the seed (:func:`~lmpfiber.errors.check_seed`) and, with ``memory``, an
    estimate of the memory needed against the memory available (:mod:`.memory`), each a
    :class:`ParameterError` raised before any work; a diluted result that does not span its
    box is a :class:`~lmpfiber.errors.PercolationWarning`."""
    params = inspect.signature(generator).parameters
    keywords = {k: p.default for k, p in params.items() if p.kind is p.KEYWORD_ONLY}
    open_ended = any(p.kind is p.VAR_KEYWORD for p in params.values())

    @functools.wraps(generator)
    def checked(**kwargs) -> Network:
        unknown = sorted(set(kwargs) - set(keywords))
        if unknown and not open_ended:
            raise ParameterError(unknown[0], f"is no keyword of model {name!r} (its keywords: "
                                             f"{', '.join(keywords)})", value=kwargs[unknown[0]])
        for key, default in keywords.items():
            if default is inspect.Parameter.empty and key not in kwargs:
                raise ParameterError(key, f"model {name!r} needs the keyword {key!r}")
        if "seed" in keywords:
            check_seed(kwargs["seed"])
        if memory is not None:
            check_memory(name, memory, {**keywords, **kwargs})
        network = generator(**kwargs)
        if kwargs.get("z") is not None:
            warn_unless_spanning(network, f"{name} W = {kwargs.get('W')}, z = {kwargs['z']:g}, "
                                          f"seed {kwargs.get('seed')}")
        return network
    return checked


def unregister(name: str) -> None:
    """Remove the model ``name`` (:class:`ParameterError` if it is not registered)."""
    del MODELS[check_choice("model", name, MODELS)]


def lookup(name: str) -> Model:
    """The registered model ``name``; :class:`ParameterError` listing the known ones."""
    return MODELS[check_choice("model", name, MODELS)]


def generate(model: str, **kwargs) -> Network:
    """Build a network of the named model, e.g. ``generate("triangular", W=20, z=3.3, seed=1)``."""
    return lookup(model).generator(**kwargs)
