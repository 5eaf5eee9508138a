"""Typed exceptions of lmpfiber (``docs/errors.md``) and the checks that raise them.

Every error is a :class:`LmpfiberError`. Bad input is a :class:`ParameterError` naming the
parameter, its value and the allowed range, or a :class:`DataFileError` naming the file (and
line); a simulation that goes wrong is a :class:`SimulationError` carrying the strain and the
minimizer's state. The command line prints any of them on one line and exits with status 2.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

_UNSET = object()


class LmpfiberError(Exception):
    """Base class of all lmpfiber errors."""


class ParameterError(LmpfiberError, ValueError):
    """A parameter is outside its allowed range or has the wrong type or shape.

    ``name`` is the parameter, ``message`` says what is wrong (the allowed range and the
    value given); ``value`` and ``allowed`` hold them where the check knows them.
    """

    def __init__(self, name: str, message: str, *, value: Any = _UNSET,
                 allowed: str | None = None):
        self.name, self.message, self.allowed = name, message, allowed
        self.value = None if value is _UNSET else value
        super().__init__(f"{name}: {message}")

    def renamed(self, name: str) -> "ParameterError":
        """The same error under another parameter name (e.g. its command-line flag)."""
        copy = type(self).__new__(type(self))
        copy.__dict__.update(self.__dict__)
        copy.name = name
        Exception.__init__(copy, f"{name}: {self.message}")
        return copy


class SettingsMismatchError(ParameterError):
    """A journal or record on disk was made with other settings than the ones asked for."""


class DataFileError(LmpfiberError, ValueError):
    """A file could not be read: missing, empty, truncated, malformed or inconsistent.

    ``path`` and ``line`` (1-based) locate the fault where known; the message starts with
    ``path:line:``.
    """

    def __init__(self, message: str, *, path: Any = None, line: int | None = None):
        self.path, self.line, self.message = path, line, message
        where = "" if path is None else f"{path}:{line}: " if line else f"{path}: "
        super().__init__(where + message)


class LammpsUnavailableError(LmpfiberError, ImportError):
    """The LAMMPS Python module or its MPI library cannot be loaded."""


class SimulationError(LmpfiberError, RuntimeError):
    """A relaxation went wrong. ``gamma`` is the strain, ``step`` the last minimizer state
    (a :class:`~lmpfiber.engines.base.StepResult`: energy, stress, iterations, force norms,
    stop criterion) and ``minimizer`` the relaxation settings, each None where unknown."""

    def __init__(self, message: str, *, gamma: float | None = None, step: Any = None,
                 minimizer: Any = None):
        self.message, self.gamma, self.step, self.minimizer = message, gamma, step, minimizer
        super().__init__(message)

    def at(self, *, gamma: float | None = None, minimizer: Any = None) -> "SimulationError":
        """This error with the strain and minimizer filled in where it did not know them."""
        if self.gamma is None and gamma is not None:
            self.gamma = gamma
            text = f"{self.message} (at gamma = {gamma!r})"
            self.args = (text,)
        if self.minimizer is None:
            self.minimizer = minimizer
        return self


class ConvergenceError(SimulationError):
    """A minimization did not reach its force tolerance."""


class MinimumImageError(SimulationError):
    """A relaxed bond reached half the box width: its periodic image is ambiguous under the
    minimum-image convention (a network torn apart at large strain, or a box too small)."""


class NonFiniteError(SimulationError):
    """A relaxation gave a NaN or infinite energy, stress or position."""


class LammpsError(SimulationError):
    """LAMMPS raised an error while running a command."""


class LostAtomsError(LammpsError):
    """LAMMPS lost atoms or bond partners: a bond stretched beyond the ghost-atom shell or
    atoms flew off (a relaxation that blew up)."""


class PercolationWarning(UserWarning):
    """A generated network does not span its periodic box along every axis."""


class MixedCodeWarning(UserWarning):
    """A journal is resumed by other lmpfiber code than the code that wrote (part of) it."""


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"{left}{lo_s}, {hi_s}{right}"


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                *, lo_open: bool = False, hi_open: bool = False) -> float:
    """Return ``value`` if it is a finite number with lo <(=) value <(=) hi, else raise
    :class:`ParameterError` naming the interval and the value."""
    allowed = _interval(lo, hi, lo_open, hi_open)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a number in {allowed}, got {value!r}",
                             value=value, allowed=allowed) from None
    ok = math.isfinite(number)
    if lo is not None:
        ok &= number > lo if lo_open else number >= lo
    if hi is not None:
        ok &= number < hi if hi_open else number <= hi
    if not ok:
        raise ParameterError(name, f"must be in {allowed}, got {value!r}", value=value,
                             allowed=allowed)
    return value


def check_integer(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as an int if it is an integer in [lo, hi] (an int, a numpy integer
    or an integral float; bool and str refused), else raise :class:`ParameterError`."""
    allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
    integral = not isinstance(value, bool) and (
        hasattr(value, "__index__") or (isinstance(value, float) and value.is_integer()))
    if not integral or value < lo or (hi is not None and value > hi):
        raise ParameterError(name, f"must be an integer {allowed}, got {value!r}", value=value,
                             allowed=allowed)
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
        allowed = ", ".join(sorted(map(str, choices)))
        raise ParameterError(name, f"unknown {what or name} {value!r}; choose from {allowed}",
                             value=value, allowed=allowed)
    return value


def check_type(name: str, value: Any, kind: type | tuple[type, ...], hint: str = "") -> Any:
    """Return ``value`` if it is an instance of ``kind``, else raise :class:`ParameterError`
    naming the type expected and the one given (``hint``: how to get the right one)."""
    if not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        got = f"{type(value).__name__} {value!r}" if isinstance(value, (str, int, float)) \
            else type(value).__name__
        raise ParameterError(name, f"must be a {names}, got {got}{hint}", value=value,
                             allowed=names)
    return value


def check_seed(seed: Any) -> int:
    """A random seed: a non-negative integer (None, which would draw an irreproducible
    network, refused)."""
    if not hasattr(seed, "__index__") or isinstance(seed, bool) or seed < 0:
        why = " (None would give an irreproducible network)" if seed is None else ""
        raise ParameterError("seed", f"must be a non-negative integer{why}, got {seed!r}",
                             value=seed, allowed=">= 0")
    return int(seed)
