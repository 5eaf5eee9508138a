"""A movie of a trajectory: the force chains of every frame (matplotlib animation).

Each frame is drawn as :func:`lmpfiber.analysis.force_chains.draw_force_chains` (widths and
colours relative to the frame's largest |f|), with gamma - gamma_c and K in the corner. An
``.mp4`` is written with ffmpeg when it is on the PATH; without ffmpeg, or for ``.gif``,
a GIF with Pillow.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib import animation

from ..errors import ParameterError
from ..io.atomic import atomic_path
from .force_chains import corner, draw_force_chains, force_label
from .trajectory import FrameState

#: Output suffixes and the writer each needs.
WRITERS = {".mp4": "ffmpeg", ".gif": "pillow"}


def movie_path(path: str | os.PathLike) -> tuple[Path, str]:
    """Where the movie goes and its writer: ``.mp4`` with ffmpeg if available, else the
    ``.gif`` of the same stem with Pillow; ``.gif`` with Pillow."""
    path = Path(path)
    if path.suffix not in WRITERS:
        raise ParameterError("output", f"a movie is .mp4 or .gif, got {path.name!r}")
    if path.suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        return path.with_suffix(".gif"), "pillow"
    return path, WRITERS[path.suffix]


def frame_caption(info: pd.Series | dict) -> str:
    """gamma, gamma - gamma_c (when gamma_c is known) and K of one frame, as corner text."""
    gamma, gamma_c, K = (float(info.get(k, math.nan)) for k in ("gamma", "gamma_c", "K"))
    lines = [rf"$\gamma$ = {gamma:.6g}"]
    if math.isfinite(gamma_c):
        lines.append(rf"$\gamma - \gamma_c$ = {gamma - gamma_c:+.3g}")
    lines.append(f"K = {K:.3g}" if math.isfinite(K) else "K = -")
    return "\n".join(lines)


def shear_movie(states: list[FrameState], info: pd.DataFrame, path: str | os.PathLike, *,
                fps: float = 4.0, size: float = 5.0, dpi: int = 100,
                plane: tuple[int, int] | None = None,
                slab: tuple[float, float] | None = None) -> Path:
    """Write the movie of ``states`` (one per frame) to ``path`` and return where it went
    (:func:`movie_path`). ``info`` has one row per state with gamma, and optionally gamma_c
    and K (mu/l0 units), shown in the corner; 3D states need ``plane`` (and ``slab``)."""
    if not states:
        raise ParameterError("states", "a movie needs at least one frame")
    if len(info) != len(states):
        raise ParameterError("info", f"needs one row per frame ({len(states)}), got {len(info)}")
    if not fps > 0:
        raise ParameterError("fps", f"must be > 0, got {fps!r}")
    out, writer = movie_path(path)
    if out != Path(path):
        print(f"ffmpeg is not available: writing {out} instead of {path}", file=sys.stderr)
    rows = [row for _, row in info.iterrows()]
    fig, ax = plt.subplots(figsize=(size, size))

    def draw(k: int):
        ax.clear()
        draw_force_chains(ax, states[k], plane=plane, slab=slab)
        corner(ax, frame_caption(rows[k]) + "\n" + force_label(states[k].tensions))
        ax.set_title(f"frame {states[k].index}", fontsize=9)
        return []

    try:
        anim = animation.FuncAnimation(fig, draw, frames=len(states), blit=False)
        with atomic_path(out) as tmp:  # the temporary file keeps the suffix of the format
            anim.save(tmp, writer=writer, fps=fps, dpi=dpi)
    finally:
        plt.close(fig)
    return out

