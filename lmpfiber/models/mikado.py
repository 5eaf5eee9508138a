"""Mikado networks: straight fibers at random position and angle, crosslinked where they cross.

Lengths are in the same units as the box side W. N fibers of length L are placed with uniform
centers in the periodic W x W box and uniform angles in [0, pi); the line density is
rho = N L^2 / W^2 (N is rounded to the nearest integer, so the realized rho differs from the
requested one by less than L^2 / (2 W^2)). A fiber crosses on average 2 rho / pi others. By
default L = rho / sqrt(pi), which makes the expected number of crosslinks, N rho / pi, equal to
W^2: one crosslink per unit area, as for the lattice, Voronoi and packing models, so that W
means the same linear system size in every model.

Bonds are the fiber segments between consecutive crosslinks: a node left inside one straight
fiber (degree 2, both bonds on that fiber; the other fiber's pieces pruned, here or by
dilution) is merged away (:func:`~lmpfiber.models.dilution.merge_collinear`, exact for
central forces). Such nodes are rare in the undiluted network (~0.5% of the nodes), but
dilution makes many.

Connectivity: z of this model is counted over crosslinks, :attr:`Network.z_crosslinks`
(degree-2 nodes contracted), as the paper's "z ~ 3.4 at rho = 7": about 22% of the nodes have
degree 2 and are the last crosslink of both their fibers, a kink joining two fibers at an
angle (a freely hinged two-bar that carries load once pulled straight, so it stays a node).
At rho = 7 the crosslink connectivity is 3.46-3.47 (W = 20-100), while 2 Nb / N over all
nodes (:attr:`Network.z`) is 3.11-3.15. The ``z`` of :func:`mikado` is the crosslink one.
Rest lengths are exponentially distributed down to ~0:
the smallest l0 of a network is ~ <l0> / Nb (1e-4 to 1e-6 at W = 100), see ``min_segment``.

``min_segment``: crosslinks closer than min_segment along a fiber are merged into one node at
their centroid, repeatedly, until every rest length is >= min_segment; applied after the nodes
inside fibers are merged, so it only joins true crosslinks, and before dilution (which keeps
l0 >= min_segment). It removes the stiffest springs (K = mu / (2 l0)) at the price of the
geometry: merged crosslinks join three or more fibers (degree up to 6, z rises slightly) and
the fibers through them get a small kink (angle ~ min_segment / l0 of the neighbouring bonds),
so bending (straight fibers) is refused and a kinked degree-2 node left by dilution is kept,
not merged.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..errors import ParameterError, check_range
from ..physics.network import Box, Network
from .dilution import dilute, merge_collinear, prune_dangling
from .registry import PRUNE_AFTER, Option, register


#: Peak memory of generation per expected crosslink (bytes; measured: 1.0-1.2 kB at
#: W = 100 and 200, rho = 7).
BYTES_PER_CROSSLINK = 1500.0


def expected_crosslinks(W: float, density: float, length: float | None) -> float:
    """Expected crossings of N = rho W^2 / L^2 fibers of length L: N rho / pi
    (W^2 for the default L = rho / sqrt(pi))."""
    L = density / math.sqrt(math.pi) if length is None else length
    return density ** 2 * W ** 2 / (math.pi * L ** 2)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def crossings(centers: np.ndarray, units: np.ndarray, L: float, W: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every crossing of two fibers: fiber pairs (P, 2), arc positions (P, 2) in [-L/2, L/2]
    from each fiber's center, and the crossing points (P, 2), wrapped into the box.

    Two fibers can only cross when their centers are closer than L; with L < W/2 the minimum
    image of the center separation is the only periodic image that can cross.
    """
    tree = cKDTree(centers, boxsize=W)
    pairs = tree.query_pairs(L, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = centers[j] - centers[i]
    d -= W * np.round(d / W)
    det = _cross(units[i], units[j])
    with np.errstate(divide="ignore", invalid="ignore"):
        s = _cross(d, units[j]) / det  # c_i + s u_i = c_i + d + t u_j
        t = _cross(d, units[i]) / det
    hit = (det != 0) & (np.abs(s) <= L / 2) & (np.abs(t) <= L / 2)
    pairs, s, t = pairs[hit], s[hit], t[hit]
    points = np.mod(centers[pairs[:, 0]] + s[:, None] * units[pairs[:, 0]], W)
    points[points >= W] = 0.0
    return pairs, np.stack([s, t], axis=1), points


def _segments(pairs: np.ndarray, arcs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bonds joining consecutive crosslinks along each fiber, and their fiber ids."""
    fiber = pairs.ravel()
    node = np.repeat(np.arange(len(pairs)), 2)
    order = np.lexsort((arcs.ravel(), fiber))
    fiber, node = fiber[order], node[order]
    same = fiber[1:] == fiber[:-1]
    return np.stack([node[:-1][same], node[1:][same]], axis=1), fiber[1:][same]


def _merge_short(network: Network, min_segment: float) -> Network:
    """Contract every bond shorter than ``min_segment`` into one node at the centroid of its
    cluster, recompute rest lengths from the new positions, repeat until none is shorter."""
    net = network
    while net.n_bonds and net.rest_lengths.min() < min_segment:
        short = net.bonds[net.rest_lengths < min_segment]
        n = net.n_nodes
        adj = coo_matrix((np.ones(len(short)), (short[:, 0], short[:, 1])), shape=(n, n))
        n_clusters, label = connected_components(adj, directed=False)
        # centroid of each cluster, unwrapped around one member (clusters are far below W/2)
        anchor = np.zeros(n_clusters, dtype=np.int64)
        anchor[label[::-1]] = np.arange(n)[::-1]
        offset = net.box.minimum_image(net.positions - net.positions[anchor[label]])
        count = np.bincount(label, minlength=n_clusters)[:, None]
        mean = np.stack([np.bincount(label, weights=offset[:, k], minlength=n_clusters)
                         for k in range(2)], axis=1) / count
        positions = net.box.wrap(net.positions[anchor] + mean)
        bonds = label[net.bonds]
        keep = bonds[:, 0] != bonds[:, 1]
        bonds = bonds[keep]
        vec = net.box.minimum_image(positions[bonds[:, 1]] - positions[bonds[:, 0]])
        net = Network(positions, net.box, bonds, np.linalg.norm(vec, axis=1),
                      net.fibers[keep])
    try:
        net.angles()
    except ParameterError:
        raise ParameterError("min_segment", f"{min_segment:g} merges crosslinks so far apart "
                                            "that a fiber passes a node twice; use a smaller "
                                            "value") from None
    return net


@register("mikado",
          Option("density", "mikado: line density N L^2 / W^2 (default 7)"),
          Option("length", "mikado: fiber length L < W/2 (default density / sqrt(pi))"),
          Option("min_segment", "mikado: merge crosslinks closer than this along a fiber"),
          PRUNE_AFTER,
          summary="random straight fibers of length L crosslinked where they cross",
          memory=lambda p: BYTES_PER_CROSSLINK * expected_crosslinks(p["W"], p["density"],
                                                                     p["length"]))
def mikado(*, W: float, seed: int, density: float = 7.0, length: float | None = None,
           z: float | None = None, min_segment: float | None = None,
           prune_after: bool = False) -> Network:
    """Mikado network in a periodic W x W box, dangling ends removed, optionally diluted
    (paper, Models).

    Parameters
    ----------
    W : float
        Box side (length units), > 2 L.
    seed : int
        Seed of ``np.random.default_rng``; the same arguments give an identical network.
    density : float
        Line density rho = N L^2 / W^2, > 0 (default 7, as in the paper).
    length : float, optional
        Fiber length L in (0, W/2); default rho / sqrt(pi) (one crosslink per unit area on
        average, see the module docstring).
    z : float, optional
        Target crosslink connectivity (:attr:`Network.z_crosslinks`) in (0, z_max] (z_max:
        that of the pruned network, ~3.46 at rho = 7); None keeps the undiluted network.
    min_segment : float, optional
        If given (> 0), crosslinks closer than this along a fiber are merged, repeatedly,
        until every rest length is >= min_segment (module docstring: this removes the
        stiffest springs and kinks the fibers slightly). None (default) keeps every crossing.
    prune_after : bool
        Cut bonds until z is reached, then prune the dangling bonds (the paper's order).

    Returns
    -------
    Network

    Every crossing of two fibers is a freely hinged crosslink of degree <= 4; the bonds are the
    straight fiber segments between consecutive crosslinks (fiber id = fiber index, rest
    length as built). Fiber ends beyond the last crosslinks are no bonds; dangling bonds are
    pruned and nodes inside a single fiber merged, then the network is diluted to ``z`` over
    crosslinks (:func:`dilute`) and merged again.
    """
    W, L, n_fibers = _checked(W, density, length, min_segment)
    rng = np.random.default_rng(seed)
    centers = rng.random((n_fibers, 2)) * W
    centers[centers >= W] = 0.0
    theta = rng.random(n_fibers) * np.pi
    units = np.stack([np.cos(theta), np.sin(theta)], axis=1)

    pairs, arcs, points = crossings(centers, units, L, W)
    bonds, fibers = _segments(pairs, arcs)
    box = Box((W, W))
    rest = np.linalg.norm(box.minimum_image(points[bonds[:, 1]] - points[bonds[:, 0]]), axis=1)
    network = merge_collinear(prune_dangling(Network(points, box, bonds, rest, fibers)))
    if min_segment is not None:
        network = merge_collinear(prune_dangling(_merge_short(network, float(min_segment))))
    if z is not None:
        network = merge_collinear(dilute(network, z=z, rng=rng, crosslinks=True,
                                         prune_after=prune_after))
    return network


def _checked(W: float, density: float, length: float | None, min_segment: float | None
             ) -> tuple[float, float, int]:
    """(W, L, number of fibers) of :func:`mikado`'s arguments, each checked."""
    W = check_range("W", float(W), 0.0, None, lo_open=True)
    density = check_range("density", float(density), 0.0, None, lo_open=True)
    L = density / np.sqrt(np.pi) if length is None else float(length)
    if not 0.0 < L < W / 2:
        what = f"default length rho/sqrt(pi) = {L:.6g}" if length is None else f"length {L!r}"
        raise ParameterError("W" if length is None else "length",
                             f"fibers must be shorter than half the box (0 < L < W/2 = {W / 2:g}),"
                             f" got {what}")
    if min_segment is not None:
        check_range("min_segment", float(min_segment), 0.0, L, lo_open=True, hi_open=True)
    n_fibers = int(round(density * W * W / (L * L)))
    if n_fibers < 2:
        raise ParameterError("density", f"rho W^2 / L^2 must give >= 2 fibers, got {n_fibers}")
    return W, L, n_fibers
