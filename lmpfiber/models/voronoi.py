"""2D Voronoi networks: the edges of a periodic Voronoi tessellation of random seeds.

Lengths are in the same units as the box side W. W^2/2 seeds (rounded) are placed uniformly in
the periodic W x W box; the tessellation (scipy.spatial.Voronoi, i.e. Qhull) is computed for the
seeds and their 8 periodic images. A Voronoi vertex is identified by the three seeds of its
Delaunay triangle and their image shifts relative to each other, a Voronoi edge by its two seeds
and their relative shift, so that every periodic vertex and edge is found exactly once without
comparing floating-point positions. On the torus V = 2 n vertices (about one per unit area)
and E = 3 n edges for n seeds: every node has degree 3 (z = 3).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Voronoi

from ..errors import ParameterError, check_range
from ..physics.network import Box, Network
from .dilution import dilute, prune_dangling
from .registry import PRUNE_AFTER, register

#: Image shifts of the 3 x 3 periodic patch; index 4 is the unshifted box.
_SHIFTS = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], dtype=np.int64)
_CENTER = 4
#: Peak memory of generation per unit area, W^2 / 2 seeds and their 8 images handed to Qhull
#: (bytes; measured: 7.3-7.6 kB at W = 100 and 200).
BYTES_PER_AREA = 9000.0


def _vertex_keys(seeds: np.ndarray, n: int) -> np.ndarray:
    """Canonical key of each Voronoi vertex from its three generating points (V, 3) of the
    patch: (seed, relative image shift) triples sorted, shifted so the first has shift 0."""
    orig, shift = seeds % n, _SHIFTS[seeds // n]                        # (V, 3), (V, 3, 2)
    key = np.stack([orig, shift[..., 0], shift[..., 1]], axis=-1)       # (V, 3, 3)
    # sort the three (seed, sx, sy) rows of every vertex lexicographically
    rank = (key[..., 0] * 8 + (key[..., 1] + 2)) * 8 + (key[..., 2] + 2)
    order = np.argsort(rank, axis=1)
    key = np.take_along_axis(key, order[..., None], axis=1)
    key[..., 1:] -= key[:, :1, 1:]
    return key.reshape(len(key), 9)


@register("voronoi", PRUNE_AFTER,
          summary="edges of the Voronoi tessellation of random seeds",
          memory=lambda p: BYTES_PER_AREA * p["W"] ** 2)
def voronoi(*, W: float, seed: int, z: float | None = None, prune_after: bool = False
            ) -> Network:
    """Periodic 2D Voronoi network of round(W^2/2) random seeds in a W x W box (paper, Models).

    Parameters
    ----------
    W : float
        Box side (length units), >= 4.
    seed : int
        Seed of ``np.random.default_rng``; the same arguments give an identical network.
    z : float, optional
        Target connectivity in (0, 3]; None keeps the full tessellation (every node degree 3).
    prune_after : bool
        Cut bonds until z is reached, then prune the dangling bonds (the paper's order).

    Returns
    -------
    Network

    Nodes are the Voronoi vertices, bonds the Voronoi edges with rest length = edge length
    (stress free) and no fiber; dilution to ``z`` by :func:`dilute`, then pruning.
    """
    W = check_range("W", float(W), 4.0, None)
    n = int(round(W * W / 2))
    rng = np.random.default_rng(seed)
    points = rng.random((n, 2)) * W
    vor = Voronoi((points[None] + W * _SHIFTS[:, None]).reshape(-1, 2))

    node, positions = _periodic_graph(vor, n)
    box = Box((W, W))
    positions = box.wrap(positions)
    rest = np.linalg.norm(box.minimum_image(positions[node[:, 1]] - positions[node[:, 0]]), axis=1)
    network = Network(positions, box, node, rest)
    if z is not None:
        network = dilute(network, z=z, rng=rng, prune_after=prune_after)
    return prune_dangling(network)


def _periodic_graph(vor: Voronoi, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(edges as node pairs (3n, 2), node positions (2n, 2), unwrapped) of the periodic
    tessellation ``vor`` of n central seeds and their 8 images (module docstring)."""
    # generating points of every vertex, from the regions of the patch points
    regions = [vor.regions[r] for r in vor.point_region]
    owner = np.repeat(np.arange(len(regions)), [len(r) for r in regions])
    vertex = np.fromiter((v for r in regions for v in r), dtype=np.int64, count=len(owner))
    finite = vertex >= 0
    owner, vertex = owner[finite], vertex[finite]
    order = np.argsort(vertex, kind="stable")
    owner, vertex = owner[order], vertex[order]

    # every periodic edge once: ridges with both seeds central, and of the two translated
    # copies of a ridge between a central and a shifted seed the one in canonical order
    rp, rv = vor.ridge_points, np.asarray(vor.ridge_vertices)
    p, q = rp[:, 0], rp[:, 1]
    swap = (p // n) != _CENTER
    p, q = np.where(swap, q, p), np.where(swap, p, q)
    rel = _SHIFTS[q // n] - _SHIFTS[p // n]
    op, oq = p % n, q % n
    forward = (op < oq) | ((op == oq) & ((rel[:, 0] > 0) | ((rel[:, 0] == 0) & (rel[:, 1] > 0))))
    keep = (p // n == _CENTER) & ((q // n == _CENTER) | forward) & (rv >= 0).all(axis=1)
    edges = rv[keep]

    # the three generating points of each edge end, and the canonical vertex keys
    ends = np.unique(edges)
    start = np.searchsorted(vertex, ends)
    if (np.searchsorted(vertex, ends, side="right") - start != 3).any():
        raise ParameterError("seed", "degenerate tessellation (a vertex with four co-circular "
                                     "seeds); use another seed")
    keys = _vertex_keys(owner[start[:, None] + np.arange(3)], n)
    unique_keys, node_of_end = np.unique(keys, axis=0, return_inverse=True)
    node = node_of_end.reshape(-1)[np.searchsorted(ends, edges)]
    positions = np.empty((len(unique_keys), 2))
    positions[node_of_end.reshape(-1)] = vor.vertices[ends]
    if len(unique_keys) != 2 * n or len(edges) != 3 * n:
        raise ParameterError("seed", f"periodic tessellation has {len(unique_keys)} vertices and "
                                     f"{len(edges)} edges instead of {2 * n} and {3 * n}; use "
                                     "another seed")
    return node, positions
