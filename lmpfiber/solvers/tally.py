"""What the Newton relaxation costs: factorizations, Newton attempts and their CPU seconds.

One running :class:`Tally` per thread (:func:`tally`); the factorizations of
:mod:`.factorization` and :func:`lmpfiber.solvers.polish_bonds` add to it. Reading it never
changes a result: benchmarks take differences of two :meth:`Tally.snapshot` calls
(``benchmarks/three_d.py``). Seconds are CPU seconds of the process (``time.process_time``).
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from typing import Iterator


@dataclass
class Tally:
    """Running counts of one thread.

    factorizations     numeric factorizations of shifted Hessians (either backend)
    factor_seconds     CPU seconds spent in them
    attempts           Newton attempts (:func:`lmpfiber.solvers.polish_bonds` calls)
    newton_iterations  trust-region iterations of those attempts
    newton_seconds     CPU seconds of those attempts (factorizations included)
    """

    factorizations: int = 0
    factor_seconds: float = 0.0
    attempts: int = 0
    newton_iterations: int = 0
    newton_seconds: float = 0.0

    def snapshot(self) -> dict:
        """The counts now, as a dict (a copy)."""
        return asdict(self)


_local = threading.local()


def tally() -> Tally:
    """This thread's running :class:`Tally`."""
    if not hasattr(_local, "tally"):
        _local.tally = Tally()
    return _local.tally


@contextmanager
def counted_factorization() -> Iterator[None]:
    """Count one factorization and its CPU seconds."""
    t = tally()
    start = time.process_time()
    try:
        yield
    finally:
        t.factorizations += 1
        t.factor_seconds += time.process_time() - start


def count_attempt(iterations: int, seconds: float) -> None:
    """Count one Newton attempt of ``iterations`` iterations and ``seconds`` CPU seconds."""
    t = tally()
    t.attempts += 1
    t.newton_iterations += int(iterations)
    t.newton_seconds += float(seconds)
