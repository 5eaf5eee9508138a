"""The model registry: each network model registers its generator and its options once.

A model module decorates its generator with :func:`register`, naming the generator's
model-specific keywords as :class:`Option` entries; the command line builds its options from
the registry, so a new model touches one file (``docs/howto-add-model.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..errors import ParameterError, check_choice
from ..physics.network import Network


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


@dataclass(frozen=True)
class Model:
    """A registered network model: its name, generator and model-specific options."""

    name: str
    generator: Callable[..., Network]
    options: tuple[Option, ...] = ()
    summary: str = ""


#: Every registered model, by name.
MODELS: dict[str, Model] = {}


def register(name: str, *options: Option, summary: str = ""
             ) -> Callable[[Callable[..., Network]], Callable[..., Network]]:
    """Decorator registering a generator ``f(*, W, seed, ...) -> Network`` as model ``name``
    with its model-specific ``options``."""
    def add(generator: Callable[..., Network]) -> Callable[..., Network]:
        if name in MODELS:
            raise ParameterError("name", f"model {name!r} is registered already")
        MODELS[name] = Model(name, generator, tuple(options), summary)
        return generator
    return add


def unregister(name: str) -> None:
    """Remove the model ``name`` (:class:`ParameterError` if it is not registered)."""
    del MODELS[check_choice("model", name, MODELS)]


def lookup(name: str) -> Model:
    """The registered model ``name``; :class:`ParameterError` listing the known ones."""
    return MODELS[check_choice("model", name, MODELS)]


def generate(model: str, **kwargs) -> Network:
    """Build a network of the named model, e.g. ``generate("triangular", W=20, z=3.3, seed=1)``."""
    return lookup(model).generator(**kwargs)
