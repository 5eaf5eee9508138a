"""Triangular (and phantomized triangular) fiber networks on a periodic lattice (paper, Sec. II).

Lengths are in units of the lattice spacing l0 = 1. The W x W lattice sits in a rectangular
periodic box Lx = W, Ly = W sqrt(3)/2; node (i, j), index j W + i, is at
x = i + (j mod 2)/2, y = j sqrt(3)/2. Fibers are the straight lattice lines along 0, 60 and 120
degrees, deposited as fibers of W bonds: a horizontal line closes after W bonds (one fiber, a
ring), an inclined line only after 2W bonds and holds two fibers of W consecutive bonds.

The full lattice has 3W fibers, 3W^2 bonds and z = 6; every bond carries a fiber id. Each
inclined line is split into its two fibers at a random offset; phantomization never detaches
a line at one of its fiber ends. After the cut, :func:`dilute` brings the network to ``z``
and :func:`prune_dangling` removes dangling bonds, so the target z is reached within one
bond after pruning (|z_final - z| <= 2 / N_final). Rest lengths are the built bond lengths
(stress free).

Phantomization: at every node one of the three crossing lattice lines is detached at random;
its two bonds at the node merge into one straight bond skipping the node (rest length 2, 3,
... for chains of detachments).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..physics.network import Box, Network
from .dilution import dilute, prune_dangling
from .registry import PRUNE_AFTER, Option, register

_SQRT3_2 = np.sqrt(3.0) / 2.0
#: Peak memory of generation per lattice site (bytes; measured: 1.5 kB at W = 200 and 400).
BYTES_PER_SITE = 2000.0


def _check_w(W: int) -> int:
    if isinstance(W, bool) or not isinstance(W, (int, np.integer)) or W < 4 or W % 2:
        raise ParameterError("W", "must be an even integer >= 4 (a periodic triangular lattice "
                                  f"in a rectangular box needs an even number of rows), got {W!r}")
    return int(W)


def _lattice_lines(W: int) -> list[tuple[int, np.ndarray]]:
    """Closed lattice lines as (direction, node sequence along the line); the bond k of a line
    joins nodes k and k+1 (cyclically). Directions 0, 1, 2 are 0, 60, 120 degrees."""
    i, j = np.meshgrid(np.arange(W), np.arange(W))
    i, j = i.ravel(), j.ravel()
    odd = j % 2
    step = {0: (i + 1) % W + W * j,
            1: (i + odd) % W + W * ((j + 1) % W),
            2: (i - 1 + odd) % W + W * ((j + 1) % W)}
    lines = []
    for d, nxt in step.items():
        # horizontal lines start at (0, j); inclined lines at (i, 0), i < W/2, span 2W rows
        starts, length = (np.arange(W) * W, W) if d == 0 else (np.arange(W // 2), 2 * W)
        path = np.empty((len(starts), length), dtype=np.int64)
        cur = starts
        for k in range(length):
            path[:, k] = cur
            cur = nxt[cur]
        lines.extend((d, p) for p in path)
    return lines


@register("triangular",
          Option("cut", "triangular: keep system-spanning fibers", None, flag="--no-cut",
                 invert=True),
          Option("phantom", "triangular: phantomize (z <= 4)", None),
          PRUNE_AFTER,
          summary="diluted (or phantomized) triangular lattice of straight fibers",
          memory=lambda p: BYTES_PER_SITE * p["W"] ** 2)
def triangular(*, W: int, z: float | None = None, seed: int, cut: bool = True,
               phantom: bool = False, prune_after: bool = False) -> Network:
    """Triangular fiber network of W x W nodes, optionally phantomized, cut and diluted.

    Parameters
    ----------
    W : int
        Lattice size, even, >= 4: box Lx = W, Ly = W sqrt(3)/2, lattice spacing 1.
    seed : int
        Seed of ``np.random.default_rng``; the same arguments give an identical network.
    z : float, optional
        Target connectivity 2 Nb / N in (0, z_max], z_max the connectivity after
        phantomization and cutting; None keeps the undiluted network.
    cut : bool
        Remove one random bond from every fiber (no system-spanning fibers; default True).
    phantom : bool
        At every node detach one of the three crossing lattice lines at random (module
        docstring); the full phantomized lattice has z = 4.
    prune_after : bool
        Cut bonds until z, then prune the dangling bonds (the paper's order, :func:`dilute`);
        default False: z is the connectivity after pruning.

    Returns
    -------
    Network

    Raises
    ------
    ParameterError
        A bad W or z, or (name ``"W"``) phantomization chaining a bond over half a box period
        (about W/2 lattice spacings): common at W <= 12, rare from W = 20 on.
    """
    W = _check_w(W)
    rng = np.random.default_rng(seed)
    n = W * W
    lines = _lattice_lines(W)
    line_fibers, end_nodes = _fibers(lines, W, rng)
    detached = np.full(n, -1)
    if phantom:
        weight = rng.random((n, 3))
        for d, nodes in end_nodes:
            weight[nodes, d] = -1.0  # fiber ends are not detachable
        detached = weight.argmax(axis=1)
    bonds, rest, fibers = _bonds(lines, line_fibers, detached, W)
    if cut:
        keep = _one_cut_per_fiber(fibers, rng)
        bonds, rest, fibers = bonds[keep], rest[keep], fibers[keep]
    box = Box((float(W), W * _SQRT3_2))
    i, j = np.arange(n) % W, np.arange(n) // W
    positions = np.stack([i + 0.5 * (j % 2), j * _SQRT3_2], axis=1)
    try:
        network = Network(positions, box, bonds, rest, fibers)
    except ParameterError as exc:
        raise ParameterError("W", f"phantomization made a bond of length {rest.max():g} that "
                                  f"the minimum-image convention cannot hold ({exc}); use a "
                                  f"larger W than {W} or another seed") from None
    if z is not None:
        network = dilute(network, z=z, rng=rng, prune_after=prune_after)
    return prune_dangling(network)


def _fibers(lines: list[tuple[int, np.ndarray]], W: int, rng: np.random.Generator
            ) -> tuple[list[np.ndarray], list[tuple[int, np.ndarray]]]:
    """Fiber id of every lattice bond along each line, and the (direction, end nodes) of the
    fibers of each inclined line, which is split into two fibers at a random offset."""
    line_fibers, end_nodes = [], []
    n_fibers = 0
    for d, path in lines:
        if d == 0:
            line_fibers.append(np.full(W, n_fibers))
            n_fibers += 1
        else:
            offset = int(rng.integers(W))
            k = (np.arange(2 * W) - offset) % (2 * W)
            line_fibers.append(n_fibers + k // W)
            end_nodes.append((d, path[[offset, offset + W]]))
            n_fibers += 2
    return line_fibers, end_nodes


def _bonds(lines: list[tuple[int, np.ndarray]], line_fibers: list[np.ndarray],
           detached: np.ndarray, W: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(bonds, rest lengths, fiber ids) along every line, skipping the nodes where the line
    is ``detached`` (phantomization: the two bonds merge into one straight bond)."""
    bonds, rest, fibers = [], [], []
    for (d, path), fib in zip(lines, line_fibers):
        kept = np.flatnonzero(detached[path] != d)
        if not kept.size:
            raise ParameterError("W", f"phantomization detached a whole lattice line; "
                                      f"use a larger W than {W} or another seed")
        nxt = np.roll(kept, -1)
        bonds.append(np.stack([path[kept], path[nxt]], axis=1))
        rest.append((nxt - kept - 1) % len(path) + 1.0)
        fibers.append(fib[kept])
    return np.concatenate(bonds), np.concatenate(rest), np.concatenate(fibers)


def _one_cut_per_fiber(fibers: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Mask of the bonds kept when one random bond of every fiber is cut."""
    first = np.lexsort((rng.random(len(fibers)), fibers))
    is_first = np.r_[True, fibers[first][1:] != fibers[first][:-1]]
    keep = np.ones(len(fibers), dtype=bool)
    keep[first[is_first]] = False
    return keep
