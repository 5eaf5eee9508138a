"""The observables registry: what the protocol records for every relaxed state.

An observable is a function of a :class:`RelaxedState` returning a dict of named values (the
table columns it adds); :func:`register` adds it by name, and the protocol's table gets the
columns of every registered observable, in registration order (``docs/howto-add-observable.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import ParameterError
from ..physics.network import Box, Network


@dataclass(frozen=True)
class RelaxedState:
    """What an observable sees of one relaxed state.

    network    the network
    positions  node positions after the relaxation, (N, dim) (length units)
    box        the periodic box at the state's strain
    mu         bond stretching modulus (energy / length)
    tensions   bond tensions f = mu (l - l0) / l0, (Nb,) (force units, tension positive)
    start      node positions before the step that made the state, (N, dim)
    dgamma     strain of that step (0: relaxed in place)
    rigid      |sigma_s| >= the protocol's threshold
    length     mean rest length (length units)
    psi_tol    relative tolerance of the participation ratio
    """

    network: Network
    positions: np.ndarray
    box: Box
    mu: float
    tensions: np.ndarray
    start: np.ndarray
    dgamma: float
    rigid: bool
    length: float
    psi_tol: float


Observable = Callable[[RelaxedState], dict[str, float]]

#: Every registered observable, by name, in registration order.
OBSERVABLES: dict[str, Observable] = {}


def register(name: str) -> Callable[[Observable], Observable]:
    """Decorator registering ``observable(state) -> {column: value}`` under ``name``."""
    def add(observable: Observable) -> Observable:
        if name in OBSERVABLES:
            raise ParameterError("name", f"observable {name!r} is registered already")
        OBSERVABLES[name] = observable
        return observable
    return add


def unregister(name: str) -> None:
    """Remove the observable ``name`` (:class:`ParameterError` if it is not registered)."""
    if OBSERVABLES.pop(name, None) is None:
        raise ParameterError("name", f"no observable {name!r} is registered")


def observe(state: RelaxedState) -> dict[str, float]:
    """The columns of every registered observable for ``state``, in registration order; two
    observables giving the same column is a :class:`ParameterError`."""
    row: dict[str, float] = {}
    for name, observable in OBSERVABLES.items():
        values = observable(state)
        clash = row.keys() & values.keys()
        if clash:
            raise ParameterError(name, f"gives columns {sorted(clash)} that another "
                                       "observable gives already")
        row.update(values)
    return row
