"""Bond forces of a relaxed network and their statistics (paper Results, Eqs. 5-6).

Pure functions of positions, box and network; no engine, no LAMMPS. Units: forces in mu
(energy/length, i.e. the paper's mu = 1 units), lengths in the lattice spacing.

* Bond tension f = mu (l - l0) / l0, tension positive (:func:`bond_tensions`).
* Participation ratio psi: fraction of bonds with |f| > ``rel_tol`` <|f|> (:func:`participation`).
* Force moments M_k = (1/Nb) sum |f|^k, one sample, no ensemble average (:func:`force_moments`).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, check_range
from ..physics.conventions import MU, bond_tension
from ..physics.network import Box, Network
from .registry import RelaxedState, register

#: Default relative tolerance of :func:`participation`: a bond carries force when
#: |f| > PSI_REL_TOL * <|f|>. Floppy bonds of a converged state carry minimizer residue
#: (|f| ~ 1e-12 at ftol = 1e-12) while <|f|> >= ~1e-8 at gamma - gamma_c = 1e-6 (K_c ~ 0.01),
#: so 1e-3 sits well between residue and the force-chain distribution.
PSI_REL_TOL = 1e-3


def bond_tensions(network: Network, positions: np.ndarray, box: Box, mu: float = MU) -> np.ndarray:
    """Signed tension of every bond, shape (Nb,), force units (tension positive)."""
    return bond_tension(network.bond_lengths(positions, box), network.rest_lengths, mu)


def participation(forces: np.ndarray, rel_tol: float = PSI_REL_TOL) -> float:
    """Participation ratio psi: fraction of bonds with |f| > rel_tol <|f|> (0 if no bond or
    no force at all). Dimensionless."""
    check_range("rel_tol", float(rel_tol), 0.0)
    a = np.abs(np.asarray(forces, dtype=float))
    if not a.size:
        return 0.0
    mean = a.mean()
    return float((a > rel_tol * mean).mean()) if mean > 0 else 0.0


def force_moments(forces: np.ndarray, orders: tuple[int, ...] = (1, 2, 3)) -> dict[int, float]:
    """M_k = (1/Nb) sum_b |f_b|^k for every k in ``orders`` (force units to the k)."""
    a = np.abs(np.asarray(forces, dtype=float))
    return {k: float(np.mean(a ** k)) if a.size else 0.0 for k in orders}


def force_histogram(forces: np.ndarray, bins: int = 40, span: float = 8.0
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Probability density of f / <|f|> (signed, tension positive) on ``bins`` equal bins of
    [-span, span]; returns (edges, density). Forces outside the span are not counted, so the
    density integrates to the fraction inside it. Zero density if no force."""
    if int(bins) != bins or bins < 1:
        raise ParameterError("bins", f"must be an integer >= 1, got {bins!r}")
    check_range("span", float(span), 0.0, lo_open=True)
    f = np.asarray(forces, dtype=float)
    edges = np.linspace(-span, span, int(bins) + 1)
    mean = np.abs(f).mean() if f.size else 0.0
    if mean == 0:
        return edges, np.zeros(int(bins))
    counts, _ = np.histogram(f / mean, bins=edges)
    return edges, counts / (f.size * np.diff(edges))


@register("participation")
def _participation(state: RelaxedState) -> dict[str, float]:
    """psi of a rigid state; 0 for a floppy one, whose bond forces are minimizer residue."""
    return {"psi": participation(state.tensions, state.psi_tol) if state.rigid else 0.0}


@register("force_moments")
def _moments(state: RelaxedState) -> dict[str, float]:
    """M1, M2, M3 of the bond tensions."""
    moments = force_moments(state.tensions)
    return {"M1": moments[1], "M2": moments[2], "M3": moments[3]}
