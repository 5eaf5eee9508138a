"""The tensional backbone of a relaxed state (paper Fig. 3a, Fig. A7b).

Bonds carrying force are drawn with a width and colour growing with |f| relative to the
largest |f| of the state: tension in :data:`TENSION_CMAP`, compression in
:data:`COMPRESSION_CMAP`; zero-force bonds thin and grey. A bond carries force when
|f| > ``rel_tol`` <|f|>, the rule of the participation ratio psi
(:func:`lmpfiber.observables.participation`), so the coloured fraction of the bonds is psi.
Bonds are drawn through the periodic box (:func:`lmpfiber.analysis.snapshot.draw_network`);
3D networks as a projection onto a coordinate plane, or a slice of it.
"""

from __future__ import annotations

import os

import matplotlib.pyplot as plt
import numpy as np

from ..errors import ParameterError
from ..observables.forces import PSI_REL_TOL, participation
from .snapshot import draw_network
from .style import write_figure
from .trajectory import FrameState

TENSION_CMAP = "YlOrRd"
COMPRESSION_CMAP = "PuBu"
ZERO_COLOR = "0.8"


def force_classes(tensions: np.ndarray, rel_tol: float = PSI_REL_TOL
                  ) -> dict[str, np.ndarray]:
    """Boolean masks ``tension``, ``compression`` and ``zero`` of the bonds: carrying force
    when |f| > rel_tol <|f|> (all zero when no bond carries any force)."""
    f = np.asarray(tensions, dtype=float)
    mean = np.abs(f).mean() if f.size else 0.0
    loaded = np.abs(f) > rel_tol * mean if mean > 0 else np.zeros(f.shape, dtype=bool)
    return {"tension": loaded & (f > 0), "compression": loaded & (f < 0), "zero": ~loaded}


def draw_force_chains(ax, state: FrameState, *, rel_tol: float = PSI_REL_TOL,
                      max_width: float = 3.0, plane: tuple[int, int] | None = None,
                      slab: tuple[float, float] | None = None) -> dict[str, object]:
    """Draw the bonds of ``state`` by force on ``ax`` (a 2D axes; 3D states need ``plane``,
    e.g. (0, 2), and optionally a ``slab``). Widths run from 0.4 to ``max_width`` points with
    |f| / max |f|. Returns the line collections by class (tension, compression, zero)."""
    if state.network.dim == 3 and plane is None:
        raise ParameterError("plane", "a 3D state is drawn as a projection: give two axes, "
                                      "e.g. (0, 2) for the x-z shear plane")
    f = np.asarray(state.tensions, dtype=float)
    classes = force_classes(f, rel_tol)
    top = float(np.abs(f[~classes["zero"]]).max()) if (~classes["zero"]).any() else 1.0
    scaled = np.abs(f) / top
    common = dict(positions=state.positions, box=state.box, plane=plane, slab=slab)
    drawn = {"zero": draw_network(state.network, ax, select=classes["zero"], widths=0.3,
                                  color=ZERO_COLOR, **common)}
    for name, cmap in (("compression", COMPRESSION_CMAP), ("tension", TENSION_CMAP)):
        drawn[name] = draw_network(state.network, ax, select=classes[name], values=scaled,
                                   widths=0.4 + (max_width - 0.4) * scaled, cmap=cmap,
                                   vmin=-0.3, vmax=1.0, outline=False, **common)
    return drawn


def force_chain_figure(state: FrameState, path: str | os.PathLike, *,
                       title: str | None = None, rel_tol: float = PSI_REL_TOL,
                       plane: tuple[int, int] | None = None,
                       slab: tuple[float, float] | None = None, size: float = 6.0,
                       dpi: int = 200) -> None:
    """Write the force-chain picture of ``state`` to ``path`` (format of its suffix), psi and
    max |f| in the corner (options as :func:`draw_force_chains`; ``size`` the figure side in
    inches)."""
    fig, ax = plt.subplots(figsize=(size, size))
    try:
        draw_force_chains(ax, state, rel_tol=rel_tol, plane=plane, slab=slab)
        corner(ax, force_label(state.tensions, rel_tol))
        ax.set_title(title if title is not None else f"frame {state.index}: "
                     rf"$\gamma$ = {state.gamma:.6g}", fontsize=9)
        write_figure(fig, path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)


def force_label(tensions: np.ndarray, rel_tol: float = PSI_REL_TOL) -> str:
    """psi and the largest tension and compression, as corner text."""
    f = np.asarray(tensions, dtype=float)
    return (rf"$\psi$ = {participation(f, rel_tol):.3f}" "\n"
            f"max tension {max(f.max(), 0.0):.3g}\nmax compression {max(-f.min(), 0.0):.3g}")


def corner(ax, text: str) -> None:
    """``text`` in the upper left corner of ``ax``, on a white box."""
    ax.text(0.02, 0.98, text, transform=ax.transAxes, va="top", ha="left", fontsize=8,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"})
