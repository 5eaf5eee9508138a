"""lmpfiber: mechanics of athermal fiber networks with LAMMPS."""

from .errors import (ConvergenceError, DataFileError, LammpsError, LammpsUnavailableError,
                     LmpfiberError, MixedCodeWarning, ParameterError)
from .physics.network import Box, Network
from .provenance import code_digest  # the digest of the code as imported (first, once)

__version__ = "0.1.0"

__all__ = ["Box", "Network", "LmpfiberError", "ParameterError", "DataFileError",
           "LammpsError", "LammpsUnavailableError", "ConvergenceError", "MixedCodeWarning",
           "code_digest", "load_trajectory", "__version__"]


def __getattr__(name: str):
    """``load_trajectory`` (:mod:`lmpfiber.analysis.trajectory`), imported on first use so that
    ``import lmpfiber`` does not load MDAnalysis."""
    if name == "load_trajectory":
        from .analysis.trajectory import load_trajectory
        return load_trajectory
    raise AttributeError(f"module 'lmpfiber' has no attribute {name!r}")
