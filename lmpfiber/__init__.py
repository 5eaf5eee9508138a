"""lmpfiber: mechanics of athermal fiber networks with LAMMPS."""

from .errors import (ConvergenceError, DataFileError, LammpsError, LammpsUnavailableError,
                     LmpfiberError, MixedCodeWarning, ParameterError)
from .network import Box, Network

__version__ = "0.1.0"

__all__ = ["Box", "Network", "LmpfiberError", "ParameterError", "DataFileError",
           "LammpsError", "LammpsUnavailableError", "ConvergenceError", "MixedCodeWarning",
           "__version__"]
