"""The Newton polish of a central-force network: :func:`newton_polish` on the bond energy,
with chains of 2-coordinated nodes as ropes far past rigidity (:mod:`.chains`)."""

from __future__ import annotations

import time

import numpy as np
from threadpoolctl import threadpool_limits

from ..errors import check_choice, check_integer, check_range
from ..physics.conventions import MU
from ..physics.energy import bond_objective
from ..physics.network import Box, Network
from .chains import reduce_chains
from .factorization import Factorizations
from .supernodal import SupernodalFactorizations
from .tally import count_attempt
from .trust_region import newton_polish

#: :func:`polish_bonds` reduces chains to ropes above this rms bond strain, and leaves explicit
#: the chains whose end-to-end distance is within ``_ROPE_STRAIGHT`` of their contour.
_ROPE_STRAIN, _ROPE_STRAIGHT = 1e-3, 1e-2
#: Shift floor, in units of the stiffest bond mu / l0_min; regularizes the floppy modes.
SHIFT_FLOOR = 1e-12
#: Factorization backends of :func:`polish_bonds`: ``auto`` is CHOLMOD's supernodal Cholesky
#: in 3D, where it is 2.5-10x faster, and qdldl in 2D, where it is not slower
#: (:mod:`.supernodal`).
FACTORIZATIONS = {"qdldl": Factorizations, "cholmod": SupernodalFactorizations}


def factorization_backend(name: str, dim: int) -> type[Factorizations]:
    """The factorization class of backend ``name`` (``auto``, ``qdldl`` or ``cholmod``) for
    a network of dimension ``dim``."""
    check_choice("factorization", name, ("auto", *FACTORIZATIONS))
    return FACTORIZATIONS[("cholmod" if dim == 3 else "qdldl") if name == "auto" else name]


def polish_bonds(network: Network, positions: np.ndarray, box: Box, *, mu: float = MU,
                 ftol: float, maxiter: int = 100, stall: float | None = None,
                 factorization: str = "auto") -> tuple[np.ndarray, int, int, str]:
    """:func:`newton_polish` of a central-force network at fixed ``box`` from ``positions``
    (N, dim) until the 2-norm of the global force vector is below ``ftol`` (force units, the
    LAMMPS ``minimize`` criterion); returns (positions (N, dim), iterations, evaluations, stop).
    Used by the LAMMPS engine (``Minimizer(polish="newton")``) on positions gathered from it.

    A state strained well past rigidity (rms bond strain sqrt(2 E / (mu sum l0)) above
    ``_ROPE_STRAIN``) is polished with its chains of 2-coordinated nodes reduced to ropes
    (:mod:`.chains`, those near their contour left explicit), then the chains' inner nodes
    are put back at their minima: the reduced energy has no buckling modes, which FIRE and
    the full-network Newton drain slowly. A chain the expansion cannot lay out (a slack chain
    of unequal bonds, :meth:`.chains.ChainReduction.expand`) hands the rest of the iteration
    budget to the full network, from the expanded state. Near gamma_c the state found
    depends on the path and the reduction would change it, so states nearer rigidity, all
    floppy ones among them, are polished on the full network
    (``docs/notes/chains-as-ropes-2026-12-19.md``). ``stall``: as in :func:`newton_polish`;
    ``factorization``: the backend (:func:`factorization_backend`). Each call is counted in
    :func:`lmpfiber.solvers.tally.tally`."""
    start = time.process_time()
    check_range("ftol", float(ftol), 0.0, lo_open=True)
    maxiter = check_integer("maxiter", maxiter, 1)
    if stall is not None:
        check_range("stall", float(stall), 0.0, lo_open=True)
    x0 = np.asarray(positions, dtype=float)
    l0 = network.rest_lengths
    options = dict(dim=network.dim, gtol=float(ftol), maxiter=maxiter,
                   shift_floor=SHIFT_FLOOR * mu / float(l0.min(initial=np.inf)),
                   radius=0.1 * float(l0.min(initial=np.inf)), order_norm=2, stall=stall,
                   backend=factorization_backend(factorization, network.dim))
    full = bond_objective(network, box, mu)
    strained = full[0](x0.ravel())[0] > 0.5 * mu * _ROPE_STRAIN ** 2 * float(l0.sum())
    iterations, evaluations, stop = 0, 1, ""
    with threadpool_limits(limits=1, user_api="blas"):
        if strained:
            reduced = reduce_chains(network, x0, box, straight=_ROPE_STRAIGHT)
            x, iterations, evals, stop = newton_polish(reduced.x, *reduced.objective(mu),
                                                       **options)
            x0, unlaid = reduced.expand(x)
            evaluations += evals
            if unlaid == 0 or iterations >= maxiter:
                count_attempt(iterations, time.process_time() - start)
                return x0, iterations, evaluations, stop
            # a slack chain of unequal bonds whose arc was not found: on all nodes from there
            stop = f"ropes ({iterations} it, {unlaid} chains not laid out): {stop}; then "
            options["maxiter"] = maxiter - iterations
        x, more, evals, last = newton_polish(x0.ravel(), *full, **options)
    count_attempt(iterations + more, time.process_time() - start)
    return (x.reshape(network.n_nodes, network.dim), iterations + more, evaluations + evals,
            stop + last)
