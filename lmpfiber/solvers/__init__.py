"""Production relaxation: the trust-region Newton (qdldl) and its use on bond networks.

:func:`newton_polish` minimizes any energy given as closures; :func:`polish_bonds` applies it
to a central-force network (with chains as ropes far past rigidity, :mod:`.chains`).
"""

from .chains import ChainReduction, ChainTopology, reduce_chains
from .factorization import Factorizations, ShiftedHessian
from .polish import polish_bonds
from .trust_region import newton_polish

__all__ = ["newton_polish", "polish_bonds", "reduce_chains", "ChainReduction", "ChainTopology",
           "Factorizations", "ShiftedHessian"]
