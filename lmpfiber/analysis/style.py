"""One look for every figure: the package's matplotlib style file, colours by size, saving.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot state), inside
:func:`styled`, and written by :func:`save` as PNG and PDF (atomically, without a creation
date in the PDF). Every figure of lmpfiber is written by :func:`write_figure`: atomically, in
the format of its file's suffix.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Iterable, Iterator

import matplotlib
import matplotlib.style
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..errors import ParameterError
from ..io.atomic import atomic_path

#: The style file (package data).
STYLE = Path(__file__).with_name("lmpfiber.mplstyle")


@contextlib.contextmanager
def styled() -> Iterator[None]:
    """Context in which figures take lmpfiber's style."""
    with matplotlib.style.context(STYLE):
        yield


#: Figure margins in inches (left, right, bottom, top) and the gap between panels as a
#: fraction of a panel: fixed, so that saving needs no layout pass over every tick label.
MARGINS = (0.85, 0.2, 0.6, 0.35)
GAP = 0.42


def new_figure(nrows: int = 1, ncols: int = 1) -> tuple[Figure, np.ndarray]:
    """A styled figure of ``nrows`` x ``ncols`` panels of the style's size, and its axes array
    (shape (nrows, ncols)); call inside :func:`styled`."""
    w, h = matplotlib.rcParams["figure.figsize"]
    width, height = w * ncols, h * nrows
    fig = Figure(figsize=(width, height))
    left, right, bottom, top = MARGINS
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, wspace=GAP, hspace=GAP)
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def size_colors(sizes: Iterable[float]) -> dict:
    """A colour per system size (or other label), ordered along viridis."""
    sizes = sorted(set(sizes))
    cmap = matplotlib.colormaps["viridis"]
    if len(sizes) == 1:
        return {sizes[0]: cmap(0.35)}
    return {s: cmap(0.9 * i / (len(sizes) - 1)) for i, s in enumerate(sizes)}


def write_figure(fig: Figure, path: str | os.PathLike, **savefig) -> Path:
    """Write ``fig`` to ``path`` atomically, in the format of its suffix (``.png``, ``.pdf``,
    ``.svg``, ...; :class:`ParameterError` for one matplotlib does not write); ``savefig``:
    further keywords of :meth:`Figure.savefig`. Returns ``path``."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    known = fig.canvas.get_supported_filetypes()
    if fmt not in known:
        raise ParameterError("output", f"{path}: no figure format {path.suffix!r}; choose a "
                                       f"suffix of {', '.join('.' + k for k in sorted(known))}",
                             value=str(path))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, **savefig)
    return path


def save(fig: Figure, folder: str | os.PathLike, name: str,
         formats: Iterable[str] = ("png", "pdf")) -> list[str]:
    """Write ``fig`` as ``folder/name.<format>`` for each format; return the file names."""
    files = []
    with styled():
        for fmt in formats:
            meta = {"CreationDate": None} if fmt == "pdf" else {"Software": None}
            files.append(write_figure(fig, Path(folder) / f"{name}.{fmt}", metadata=meta).name)
    return files


def legend_by_size(ax: Axes, title: str = "W") -> None:
    """A legend of the labelled artists of ``ax``, titled by the size symbol."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(title=title)


def shade_finite_size(ax: Axes, x_max: float = 1.0) -> None:
    """Shade the finite-size-dominated region x < ``x_max`` (paper Figs. 9, A10); call after
    the data are drawn (the x limits stay)."""
    lo, hi = ax.get_xlim()
    if lo < x_max:
        ax.axvspan(lo, min(x_max, hi), color="0.88", zorder=0, lw=0)
    ax.set_xlim(lo, hi)


def histograms(ax: Axes, values: dict, *, xlabel: str, density: bool = True) -> None:
    """Step histograms of ``values[label]`` on shared bins, one colour per label."""
    pooled = np.concatenate([np.asarray(v, float) for v in values.values()])
    pooled = pooled[np.isfinite(pooled)]
    if pooled.size == 0:
        return
    edges = np.histogram_bin_edges(pooled, bins=min(30, max(5, int(np.sqrt(pooled.size)))))
    colors = size_colors(values)
    for label, v in sorted(values.items()):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=edges, density=density, histtype="step", color=colors[label],
                    label=str(label))
    ax.set(xlabel=xlabel, ylabel="probability density" if density else "count")
