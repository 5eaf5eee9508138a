"""Pictures of networks (matplotlib, Agg backend; the format of the suffix): snapshots and
bond-length distributions.

Bonds are drawn through the periodic box (paper Fig. A1): each bond starts at its first node
wrapped into the primary cell and runs along its minimum-image vector; where it leaves the
cell it is cut at the cell faces and the pieces are translated back into the cell. This works
for tilted (sheared) boxes and in 3D (a 3D axes view).
"""

from __future__ import annotations

import os
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
from matplotlib.collections import LineCollection  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import ParameterError  # noqa: E402
from ..physics.network import Box, Network  # noqa: E402
from .style import write_figure  # noqa: E402


def periodic_segments(network: Network, positions: np.ndarray | None = None,
                      box: Box | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Line pieces of every bond inside the primary cell.

    Returns ``(segments, bond)``: segments (M, 2, dim) start and end points (length units),
    bond (M,) the bond index of each piece. A bond is split at most once per cell axis
    (bonds span less than half a period), so M <= (dim + 1) Nb.
    """
    pos = network.positions if positions is None else np.asarray(positions, dtype=float)
    box = network.box if box is None else box
    h, origin = box.matrix, np.asarray(box.origin)
    s0 = np.linalg.solve(h, (pos[network.bonds[:, 0]] - origin).T).T
    s0 -= np.floor(s0)
    ds = np.linalg.solve(h, network.bond_vectors(pos, box).T).T
    s1 = s0 + ds
    # parameter t in (0, 1) where the bond crosses the integer plane of each axis, else 1
    with np.errstate(divide="ignore", invalid="ignore"):
        plane = np.where(s1 >= 1.0, 1.0, 0.0)
        t = np.where((s1 >= 1.0) | (s1 < 0.0), (plane - s0) / ds, 1.0)
    cuts = np.sort(np.column_stack([np.zeros(len(s0)), t, np.ones(len(s0))]), axis=1)
    ta, tb = cuts[:, :-1], cuts[:, 1:]                                     # (Nb, dim + 1)
    bond, piece = np.nonzero(tb > ta)
    ta, tb = ta[bond, piece, None], tb[bond, piece, None]
    shift = np.floor(s0[bond] + 0.5 * (ta + tb) * ds[bond])
    start = s0[bond] + ta * ds[bond] - shift
    end = s0[bond] + tb * ds[bond] - shift
    segments = np.stack([start @ h.T + origin, end @ h.T + origin], axis=1)
    return segments, bond


def _cell_outline(box: Box) -> np.ndarray:
    """Edges of the cell as segments (E, 2, dim)."""
    dim = box.dim
    corners = np.array(np.meshgrid(*[[0, 1]] * dim, indexing="ij")).reshape(dim, -1).T
    edges = [(a, b) for a in range(len(corners)) for b in range(a + 1, len(corners))
             if np.abs(corners[a] - corners[b]).sum() == 1]
    pts = corners @ box.matrix.T + np.asarray(box.origin)
    return np.array([[pts[a], pts[b]] for a, b in edges])


def plane_segments(segments: np.ndarray, bond: np.ndarray, plane: tuple[int, int],
                   slab: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """3D pieces (M, 2, 3) projected onto the coordinate ``plane`` (two axes, e.g. (0, 2) for
    the x-z shear plane), optionally only those whose midpoint lies in ``slab`` = (lo, hi)
    along the third axis (a slice); returns (segments (M', 2, 2), bond (M',))."""
    plane = tuple(int(a) for a in plane)
    if len(plane) != 2 or len(set(plane)) != 2 or not set(plane) <= {0, 1, 2}:
        raise ParameterError("plane", f"must be two different axes of 0, 1, 2, got {plane}")
    if slab is not None:
        depth = ({0, 1, 2} - set(plane)).pop()
        mid = segments[:, :, depth].mean(axis=1)
        keep = (mid >= slab[0]) & (mid < slab[1])
        segments, bond = segments[keep], bond[keep]
    return segments[:, :, list(plane)], bond


def _bond_lines(network: Network, positions: np.ndarray | None, box: Box,
                select: np.ndarray | None, plane: tuple[int, int] | None,
                slab: tuple[float, float] | None):
    """The periodic pieces of the selected bonds and the cell outline, projected to ``plane``
    if one is given (3D)."""
    segments, bond = periodic_segments(network, positions, box)
    if select is not None:
        select = np.asarray(select, dtype=bool)
        if select.shape != (network.n_bonds,):
            raise ParameterError("select", f"needs one flag per bond ({network.n_bonds}), got "
                                           f"shape {select.shape}")
        keep = select[bond]
        segments, bond = segments[keep], bond[keep]
    outline = _cell_outline(box)
    if plane is not None:
        if network.dim != 3:
            raise ParameterError("plane", "projects 3D networks only")
        segments, bond = plane_segments(segments, bond, plane, slab)
        outline = outline[:, :, list(plane)]
    return segments, bond, outline


def draw_network(network: Network, ax, *, positions: np.ndarray | None = None,
                 box: Box | None = None, values: np.ndarray | None = None,
                 widths: np.ndarray | float = 0.6, color: str = "0.2", cmap: str = "viridis",
                 vmin: float | None = None, vmax: float | None = None,
                 select: np.ndarray | None = None, plane: tuple[int, int] | None = None,
                 slab: tuple[float, float] | None = None, outline: bool = True):
    """Draw the bonds (and the cell outline) on ``ax``; return the bond collection.

    values  per-bond numbers (e.g. tension) mapped to colours with ``cmap`` (else ``color``)
    widths  line width(s) in points, scalar or per bond
    select  boolean mask of the bonds to draw (default all)
    plane   3D only: draw on a 2D axes the projection onto two axes, e.g. (0, 2) (the x-z
            shear plane); ``slab`` = (lo, hi) keeps the pieces whose midpoint lies in it along
            the third axis (a slice)
    ax      a 2D axes for 2D networks (and projections), a 3D axes (``projection="3d"``) else
    """
    box = network.box if box is None else box
    segments, bond, cell = _bond_lines(network, positions, box, select, plane, slab)
    widths = np.broadcast_to(np.asarray(widths, dtype=float), (network.n_bonds,))
    flat = network.dim == 2 or plane is not None
    kind = LineCollection if flat else Line3DCollection
    lines = kind(segments, linewidths=widths[bond], capstyle="round")
    if values is None:
        lines.set_color(color)
    else:
        values = np.asarray(values, dtype=float)
        if values.shape != (network.n_bonds,):
            raise ParameterError("values", f"needs one value per bond ({network.n_bonds}), got "
                                           f"shape {values.shape}")
        lines.set_array(values[bond])
        lines.set_cmap(cmap)
        lines.set_clim(vmin, vmax)
    collections = ([kind(cell, colors="0.6", linewidths=0.8, linestyles="--")] if outline
                   else []) + [lines]
    if flat:
        for c in collections:
            ax.add_collection(c)
        lo = cell.reshape(-1, 2)
        ax.set(xlim=(lo[:, 0].min(), lo[:, 0].max()), ylim=(lo[:, 1].min(), lo[:, 1].max()))
        ax.set_aspect("equal")
        names = "xyz"
        ax.set(xlabel=names[plane[0]] if plane else "x", ylabel=names[plane[1]] if plane else "y")
        return lines
    for c in collections:
        ax.add_collection3d(c)
    lo = cell.reshape(-1, 3)
    ax.set(xlim=(lo[:, 0].min(), lo[:, 0].max()), ylim=(lo[:, 1].min(), lo[:, 1].max()),
           zlim=(lo[:, 2].min(), lo[:, 2].max()), xlabel="x", ylabel="y", zlabel="z")
    ax.set_box_aspect(np.ptp(lo, axis=0))
    return lines


def snapshot(network: Network, path: str | os.PathLike, *, positions: np.ndarray | None = None,
             box: Box | None = None, values: np.ndarray | None = None,
             widths: np.ndarray | float = 0.6, cmap: str = "viridis", label: str | None = None,
             title: str | None = None, size: float = 6.0, dpi: int = 200) -> None:
    """Write a picture of the network to ``path`` (options as in :func:`draw_network`;
    ``label`` names the colour bar of ``values``, ``size`` is the figure side in inches)."""
    fig = plt.figure(figsize=(size, size))
    ax = fig.add_subplot(projection="3d" if network.dim == 3 else None)
    try:
        lines = draw_network(network, ax, positions=positions, box=box, values=values,
                             widths=widths, cmap=cmap)
        if values is not None:
            fig.colorbar(lines, ax=ax, shrink=0.8, label=label)
        ax.set_title(title if title is not None else repr(network), fontsize=9)
        write_figure(fig, path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)


def bond_length_distribution(networks: Mapping[str, Network | Sequence[Network]],
                             path: str | os.PathLike, *, bins: int = 40, dpi: int = 150) -> None:
    """Histogram (probability density, log scale) of l0 / <l0> for each named network (or
    pooled list of networks), one figure (paper Fig. A2: the exponential-like tails of the Mikado
    and Voronoi bond-length distributions)."""
    fig, ax = plt.subplots(figsize=(5, 4))
    try:
        for name, nets in networks.items():
            nets = [nets] if isinstance(nets, Network) else list(nets)
            l0 = np.concatenate([n.rest_lengths for n in nets])
            density, edges = np.histogram(l0 / l0.mean(), bins=bins, density=True)
            keep = density > 0
            ax.semilogy(0.5 * (edges[1:] + edges[:-1])[keep], density[keep], "o-", ms=3,
                        label=rf"{name} ($\langle \ell_0 \rangle$ = {l0.mean():.3g})")
        ax.set(xlabel=r"$\ell_0 / \langle \ell_0 \rangle$", ylabel="probability density")
        ax.legend()
        write_figure(fig, path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
