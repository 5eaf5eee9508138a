"""Memory a generator needs, checked against the memory available before it starts.

A model registers ``memory(params)``, the bytes its generator needs for the given keywords
(an upper estimate from the peak of measured runs; ``tests/models/test_memory.py`` checks it
against the measured peak). :func:`check_memory` refuses a request that would not fit, with
the largest W that does, instead of an allocation failing minutes (or gigabytes) in.
"""

from __future__ import annotations

import math
import os
from typing import Any, Callable

from ..errors import ParameterError


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation (``MemAvailable`` of /proc/meminfo,
    else the free physical pages), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def human(size: float) -> str:
    """A byte count as e.g. '74.5 GiB'."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if size < 1024 or unit == "PiB":
            return f"{size:.3g} {unit}"
        size /= 1024.0
    raise AssertionError("unreachable")


def _estimate(memory: Callable[[dict[str, Any]], float], params: dict[str, Any]
              ) -> float | None:
    try:
        value = float(memory(params))
    except (TypeError, ValueError, KeyError, OverflowError, ZeroDivisionError):
        return None  # a bad keyword: the generator's own checks name it
    return value if math.isfinite(value) else None


def largest_W(memory: Callable[[dict[str, Any]], float], params: dict[str, Any],
              budget: float) -> int:
    """The largest integer W below ``params["W"]`` whose estimate fits ``budget`` (0: none)."""
    lo, hi = 0, int(params["W"])
    while hi - lo > 1:
        mid = (lo + hi) // 2
        need = _estimate(memory, {**params, "W": mid})
        lo, hi = (mid, hi) if need is not None and need <= budget else (lo, mid)
    return lo


def check_memory(model: str, memory: Callable[[dict[str, Any]], float],
                 params: dict[str, Any], available: float | None = None) -> None:
    """Refuse ``params`` (:class:`ParameterError` naming W) if the estimated memory of
    ``model`` exceeds ``available`` (default :func:`available_memory`)."""
    need = _estimate(memory, params)
    available = available_memory() if available is None else available
    if need is None or available is None or need <= available:
        return
    W = params.get("W")
    hint = ""
    if isinstance(W, (int, float)) and W >= 2:
        hint = f": W must be at most {largest_W(memory, params, available)} here"
    raise ParameterError("W", f"{model} W = {W} needs about {human(need)} of memory to generate, "
                              f"but {human(available)} is available{hint}", value=W,
                         allowed=f"<= {human(available)} of memory")
