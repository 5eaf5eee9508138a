"""lmpfiber: mechanics of athermal fiber networks with LAMMPS."""

from .errors import (ConvergenceError, DataFileError, LammpsError, LammpsUnavailableError,
                     LmpfiberError, MixedCodeWarning, ParameterError)
from .physics.network import Box, Network
from .provenance import code_digest  # the digest of the code as imported (first, once)

__version__ = "0.1.0"

__all__ = ["Box", "Network", "LmpfiberError", "ParameterError", "DataFileError",
           "LammpsError", "LammpsUnavailableError", "ConvergenceError", "MixedCodeWarning",
           "code_digest", "__version__"]
