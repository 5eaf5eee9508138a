"""Network models: one module per model, each registering its generator (:mod:`.registry`).

Every generator is a pure, keyword-only function ``model(*, W, seed, ...) -> Network``; the same
arguments give an identical network. Every module of this package is imported here, so a
model registers itself by being a module of it.
"""

from __future__ import annotations

import importlib
import pkgutil

from .dilution import dilute, merge_collinear, prune_dangling
from .mikado import mikado
from .packing import packing
from .registry import MODELS, Model, Option, generate, lookup, register, unregister
from .triangular import triangular
from .voronoi import voronoi

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["MODELS", "Model", "Option", "generate", "lookup", "register", "unregister",
           "triangular", "mikado", "voronoi", "packing", "dilute", "merge_collinear",
           "prune_dangling"]
