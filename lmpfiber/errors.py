"""Typed exceptions of lmpfiber. Every error message names the offending parameter."""

from __future__ import annotations

from typing import Any, Iterable


class LmpfiberError(Exception):
    """Base class of all lmpfiber errors."""


class ParameterError(LmpfiberError, ValueError):
    """A parameter is outside its allowed range or has the wrong shape."""

    def __init__(self, name: str, message: str):
        self.name = name
        super().__init__(f"{name}: {message}")


class DataFileError(LmpfiberError, ValueError):
    """A LAMMPS data file could not be read (malformed, unsupported or inconsistent)."""


class LammpsUnavailableError(LmpfiberError, ImportError):
    """The LAMMPS Python module or its MPI library cannot be loaded."""


class LammpsError(LmpfiberError, RuntimeError):
    """LAMMPS raised an error while running a command."""


class ConvergenceError(LmpfiberError, RuntimeError):
    """A minimization did not reach its force tolerance."""


class MixedCodeWarning(UserWarning):
    """A journal is resumed by other lmpfiber code than the code that wrote (part of) it."""


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                *, lo_open: bool = False, hi_open: bool = False) -> float:
    """Return ``value`` if lo <(=) value <(=) hi, else raise :class:`ParameterError`."""
    ok = True
    if lo is not None:
        ok &= value > lo if lo_open else value >= lo
    if hi is not None:
        ok &= value < hi if hi_open else value <= hi
    if not ok or value != value:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise ParameterError(name, f"must be in {left}{lo_s}, {hi_s}{right}, got {value!r}")
    return value


def check_integer(name: str, value: Any, lo: int) -> int:
    """Return ``value`` as an int if it is an integer >= lo (bool refused), else raise
    :class:`ParameterError`."""
    if isinstance(value, bool) or int(value) != value or value < lo:
        raise ParameterError(name, f"must be an integer >= {lo}, got {value!r}")
    return int(value)


def check_choice(name: str, value: Any, choices: Iterable[Any], what: str | None = None) -> Any:
    """Return ``value`` if it is one of ``choices``, else raise :class:`ParameterError`
    ("unknown <what> ...; choose from ...", ``what`` defaulting to ``name``)."""
    choices = tuple(choices)
    try:
        known = value in choices
    except TypeError:  # unhashable
        known = False
    if not known:
        raise ParameterError(name, f"unknown {what or name} {value!r}; choose from "
                                   f"{', '.join(sorted(map(str, choices)))}")
    return value
