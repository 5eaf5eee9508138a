"""Nonaffine displacement fields between two frames (paper Fig. A5, Eq. 7).

du_NA = u - u_affine of every node from frame ``a`` to frame ``b``
(:func:`lmpfiber.observables.nonaffine_displacements` with dgamma = gamma_b - gamma_a, the
unwrapped strains), drawn as arrows at the nodes of frame ``b`` over the network (scaled, the
longest capped: :func:`draw_nonaffine`). Drawn through the periodic box: every arrow is drawn
with its periodic images and clipped to the cell, so an arrow that leaves the cell on one
side comes back on the other. 3D fields are drawn as a projection onto a coordinate plane
(the in-plane components), or a slice of it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from itertools import product

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from ..errors import ParameterError
from ..observables.nonaffinity import differential_nonaffinity, nonaffine_displacements
from .force_chains import corner
from .snapshot import draw_network
from .style import write_figure
from .trajectory import FrameState

#: Longest arrow drawn, in mean rest lengths.
CAP = 2.0


@dataclass(frozen=True)
class NonaffineField:
    """du_NA (N, dim) from frame ``start`` to frame ``end`` (length units), the strain step
    ``dgamma`` and its differential nonaffinity ``dGamma`` (Eq. 7, dimensionless)."""

    start: FrameState
    end: FrameState
    displacements: np.ndarray
    dgamma: float
    dGamma: float


def nonaffine_field(start: FrameState, end: FrameState) -> NonaffineField:
    """The nonaffine displacements from ``start`` to ``end`` (two frames of one network)."""
    if start.network is not end.network and start.network != end.network:
        raise ParameterError("end", "the two frames must be states of the same network")
    dgamma = end.gamma - start.gamma
    if dgamma == 0:
        raise ParameterError("end", f"frames {start.index} and {end.index} are at the same "
                                    f"strain {end.gamma!r}: no strain step")
    u = nonaffine_displacements(start.positions, end.positions, end.box, dgamma)
    length = float(end.network.rest_lengths.mean())
    return NonaffineField(start, end, u, dgamma, differential_nonaffinity(u, dgamma, length))


def _cell_polygon(box, plane: tuple[int, int] | None) -> np.ndarray:
    """Corners of the cell (2D) or of its projection's parallelogram spanned by the two
    in-plane cell vectors (3D), in drawing order."""
    h, o = box.matrix, np.asarray(box.origin)
    axes = (0, 1) if plane is None else plane
    a, b = h[list(axes)][:, axes[0]], h[list(axes)][:, axes[1]]
    o = o[list(axes)]
    return np.array([o, o + a, o + a + b, o + b])


def draw_nonaffine(ax, field: NonaffineField, *, scale: float | None = None,
                   plane: tuple[int, int] | None = None,
                   slab: tuple[float, float] | None = None, color: str = "C3"
                   ) -> tuple[float, int]:
    """Draw the network of ``field.end`` (grey) and the arrows of du_NA x ``scale`` on ``ax``
    (default scale: the 95th percentile arrow is 0.8 mean rest lengths l). Arrows longer than
    ``CAP`` l are drawn ``CAP`` l long (near gamma_c a few floppy parts move far more than the
    rest). 3D: ``plane`` (two axes) and optional ``slab`` along the third, by node position.
    Returns the scale and the number of capped arrows."""
    end = field.end
    if end.network.dim == 3 and plane is None:
        raise ParameterError("plane", "a 3D field is drawn as a projection: give two axes, "
                                      "e.g. (0, 2) for the x-z shear plane")
    axes = [0, 1] if plane is None else list(plane)
    x, u = end.box.wrap(end.positions), field.displacements
    if slab is not None:
        depth = ({0, 1, 2} - set(axes)).pop()
        keep = (x[:, depth] >= slab[0]) & (x[:, depth] < slab[1])
        x, u = x[keep], u[keep]
    x, u = x[:, axes], u[:, axes]
    length = float(end.network.rest_lengths.mean())
    if scale is None:
        size = np.percentile(np.linalg.norm(u, axis=1), 95) if len(u) else 0.0
        scale = 0.8 * length / size if size > 0 else 1.0
    arrow = u * scale
    reach = np.linalg.norm(arrow, axis=1)
    capped = reach > CAP * length
    arrow[capped] *= (CAP * length / reach[capped])[:, None]
    draw_network(end.network, ax, positions=end.positions, box=end.box, color="0.75",
                 widths=0.4, plane=plane, slab=slab)
    cell = _cell_polygon(end.box, plane)
    edges = (cell[1] - cell[0], cell[3] - cell[0])
    images = np.array([i * edges[0] + j * edges[1] for i, j in product((-1, 0, 1), repeat=2)])
    tails = (x[None] + images[:, None]).reshape(-1, 2)
    arrows = np.tile(arrow, (len(images), 1))
    q = ax.quiver(tails[:, 0], tails[:, 1], arrows[:, 0], arrows[:, 1], color=color,
                  angles="xy", scale_units="xy", scale=1.0, width=0.002, headwidth=4)
    q.set_clip_path(Polygon(cell, closed=True, transform=ax.transData))
    return float(scale), int(capped.sum())


def nonaffine_figure(fields: list[NonaffineField], path: str | os.PathLike, *,
                     labels: list[str] | None = None, plane: tuple[int, int] | None = None,
                     slab: tuple[float, float] | None = None, size: float = 4.5,
                     dpi: int = 200) -> None:
    """Panels of nonaffine fields side by side (Fig. A5: below, at and above gamma_c), each
    with its strains, step and dGamma in the corner; one figure (format of the suffix)."""
    if not fields:
        raise ParameterError("fields", "needs at least one nonaffine field")
    labels = labels or [""] * len(fields)
    if len(labels) != len(fields):
        raise ParameterError("labels", f"needs one label per field ({len(fields)}), got "
                                       f"{len(labels)}")
    fig, axes = plt.subplots(1, len(fields), figsize=(size * len(fields), size), squeeze=False)
    try:
        for ax, field, label in zip(axes[0], fields, labels):
            scale, capped = draw_nonaffine(ax, field, plane=plane, slab=slab)
            note = f", {capped} capped at {CAP:g} l" if capped else ""
            corner(ax, rf"$\gamma$ = {field.start.gamma:.6g} $\to$ {field.end.gamma:.6g}" "\n"
                       rf"$\delta\Gamma$ = {field.dGamma:.3g}" "\n" f"arrows x {scale:.3g}{note}")
            ax.set_title(label or f"frames {field.start.index} -> {field.end.index}",
                         fontsize=9)
        write_figure(fig, path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
