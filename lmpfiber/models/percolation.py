"""Does a periodic network span its box? The winding of its loops around the torus.

A network *spans* (percolates along) an axis of its periodic box when some loop of bonds
winds around the box along that axis: only then can it carry a stress across the box (simple
shear loads the bonds that cross the faces normal to the gradient axis, whose images the tilt
moves). Diluted below its percolation, a network falls apart into pieces that do not, such
as closed loops (z = 2), which stay floppy at any strain.

Algorithm: a breadth-first spanning forest assigns every node an unwrapped position (root at
its position, each tree bond adds its minimum-image vector); a bond whose unwrapped vector
differs from its minimum-image vector by a box translation closes a loop with that winding.
The loops of the bonds outside the forest generate all loops, so the network spans axis a
iff one of them has a non-zero winding along a.

A generator warns of a diluted network that does not span every axis
(:func:`warn_unless_spanning`); the protocol refuses one that does not span the shear
gradient axis (:func:`check_shear_spanning`), which could never become rigid.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import ParameterError, PercolationWarning
from ..physics.conventions import SHEAR_TILT
from ..physics.network import Network


def spanning_axes(network: Network) -> np.ndarray:
    """Boolean (dim,) array: does ``network`` wind around its periodic box along each axis
    (the cell vectors a, b[, c])? An empty network spans none."""
    n, dim = network.n_nodes, network.dim
    if network.n_bonds == 0:
        return np.zeros(dim, dtype=bool)
    bonds, vec = network.bonds, network.bond_vectors()
    heads = np.r_[bonds[:, 0], bonds[:, 1]]
    tails = np.r_[bonds[:, 1], bonds[:, 0]]
    steps = np.r_[vec, -vec]
    order = np.argsort(heads, kind="stable")
    heads, tails, steps = heads[order], tails[order], steps[order]
    start = np.searchsorted(heads, np.arange(n + 1))
    unwrapped = np.full((n, dim), np.nan)
    adjacency = sp.coo_matrix((np.ones(len(bonds)), (bonds[:, 0], bonds[:, 1])), shape=(n, n))
    _, component = connected_components(adjacency, directed=False)
    _, roots = np.unique(component, return_index=True)
    unwrapped[roots] = network.positions[roots]
    frontier = roots
    while frontier.size:
        count = start[frontier + 1] - start[frontier]
        edge = np.repeat(start[frontier] - np.cumsum(np.r_[0, count[:-1]]), count) \
            + np.arange(count.sum())
        new = np.isnan(unwrapped[tails[edge], 0])
        edge = edge[new]
        targets, first = np.unique(tails[edge], return_index=True)
        unwrapped[targets] = unwrapped[heads[edge[first]]] + steps[edge[first]]
        frontier = targets
    shift = (unwrapped[bonds[:, 1]] - unwrapped[bonds[:, 0]]) - vec
    winding = np.rint(np.linalg.solve(network.box.matrix, shift.T).T)
    return (winding != 0).any(axis=0)


def _axes(mask: np.ndarray) -> str:
    return ", ".join("xyz"[k] for k in np.flatnonzero(mask))


def warn_unless_spanning(network: Network, what: str) -> None:
    """A :class:`~lmpfiber.errors.PercolationWarning` if ``network`` (described by ``what``)
    does not span its box along every axis."""
    spans = spanning_axes(network)
    if not spans.all():
        warnings.warn(f"{what}: the network ({network.n_nodes} nodes, z = {network.z:.4g}) does "
                      f"not span its periodic box along {_axes(~spans)}: below this model's "
                      "percolation at this size" + (", it can carry no shear stress" if not
                                                    spans[SHEAR_TILT[network.dim][2]] else ""),
                      PercolationWarning, stacklevel=3)


def check_shear_spanning(network: Network) -> None:
    """Refuse (:class:`~lmpfiber.errors.ParameterError` "network") a network that does not
    span its box along the shear gradient (y in 2D, z in 3D): simple shear cannot strain it,
    so it stays floppy at any strain."""
    gradient = SHEAR_TILT[network.dim][2]
    if not spanning_axes(network)[gradient]:
        raise ParameterError("network", f"does not span its periodic box along "
                                        f"{'xyz'[gradient]}, the shear gradient: no strain can "
                                        "make it rigid (diluted below its percolation); use a "
                                        "higher z or a larger W")
