"""Network generators and the model registry.

Every generator is a pure, keyword-only function ``model(*, W, seed, ...) -> Network``; the same
arguments give an identical network.
"""

from __future__ import annotations

from typing import Callable

from ..errors import ParameterError
from ..physics.network import Network
from .dilution import dilute, merge_collinear, prune_dangling
from .mikado import mikado
from .packing import packing
from .triangular import triangular
from .voronoi import voronoi

#: Generator of each model name.
MODELS: dict[str, Callable[..., Network]] = {"triangular": triangular, "mikado": mikado,
                                             "voronoi": voronoi, "packing": packing}


def generate(model: str, **kwargs) -> Network:
    """Build a network of the named model, e.g. ``generate("triangular", W=20, z=3.3, seed=1)``."""
    try:
        factory = MODELS[model]
    except (KeyError, TypeError):
        raise ParameterError("model", f"unknown model {model!r}; choose from "
                                      f"{', '.join(sorted(MODELS))}") from None
    return factory(**kwargs)


__all__ = ["MODELS", "generate", "triangular", "mikado", "voronoi", "packing", "dilute",
           "merge_collinear", "prune_dangling"]
