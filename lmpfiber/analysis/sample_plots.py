"""Figures of sample records (matplotlib, Agg backend; the format of the file's suffix).

:func:`plot_record`, one sample. Left panel (paper Fig. 2): E, |sigma| and K of the sweep
versus Dgamma = gamma - gamma_c on log axes, solid for positive and dashed for negative shear.
Right panel (Fig. 3b): the participation ratio psi of every relaxed state versus |gamma|, with
gamma_c of each direction.

:func:`plot_bending`, several records of one network (paper Fig. A13a): K versus
|gamma - gamma_c| on log axes, below gamma_c (left) and above it (right), one colour per
kappa~, central-force sweeps in black.
"""

from __future__ import annotations

import os
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)

from ..physics.conventions import shear_component  # noqa: E402
from ..errors import ParameterError  # noqa: E402
from ..records import Record  # noqa: E402
from .style import write_figure  # noqa: E402

_STYLE = {1: ("-", "positive"), -1: ("--", "negative")}


def plot_record(record: Record, path: str | os.PathLike, *, dpi: int = 120) -> None:
    """Write the two-panel figure of ``record`` to ``path`` (format of its suffix)."""
    table = record.table
    comp = shear_component(int(record.metadata["network"]["dim"]))
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
    for d, (ls, label) in _STYLE.items():
        rows = table[table["direction"] == d]
        if rows.empty:
            continue
        sweep = rows[rows["phase"] == "sweep"]
        x = sweep["excess"]
        for column, color, name in (("energy", "C0", "E"), (f"sigma_{comp}", "C1", r"|$\sigma$|"),
                                    ("K", "C2", "K")):
            left.plot(x, sweep[column].abs(), ls, color=color, marker=".",
                      label=f"{name} ({label})")
        order = rows["gamma"].abs().sort_values().index
        right.plot(rows.loc[order, "gamma"].abs(), rows.loc[order, "psi"], ls, marker=".",
                   label=f"{label} shear")
        right.axvline(abs(rows["gamma_c"].iloc[0]), color="gray", ls=ls, lw=0.8)
    left.set(xscale="log", yscale="log", xlabel=r"$\gamma - \gamma_c$",
             ylabel=r"$E$, $|\sigma|$, $K$ ($\mu$ = 1)")
    left.legend(fontsize=7)
    right.set(xlabel=r"$|\gamma|$", ylabel=r"participation ratio $\psi$", ylim=(-0.02, 1.02))
    right.legend(fontsize=8)
    fig.tight_layout()
    write_figure(fig, path, dpi=dpi)
    plt.close(fig)


def plot_bending(records: Sequence[Record], path: str | os.PathLike, *, dpi: int = 120) -> None:
    """Write K (mu/l0 units) versus |gamma - gamma_c| of sample records of one network to
    ``path`` (format of its suffix): bending records
    (:func:`lmpfiber.protocol.run_bending_sample`) in both panels, central-force records
    (their sweep) above gamma_c; solid positive, dashed negative shear. Non-positive K
    (mechanical instabilities) is left off the log axes."""
    networks = [r.metadata["network"] for r in records]
    if any(n != networks[0] for n in networks[1:]):
        raise ParameterError("records", "must all be of one network (model, W, z, seed ...)")
    net = networks[0]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    ordered = sorted(records, key=lambda r: r.kappa)
    bending = [r for r in ordered if r.kappa > 0]
    colors = {id(r): plt.cm.viridis(i / max(1, len(bending) - 1)) for i, r in enumerate(bending)}
    for r in ordered:
        if r.kappa > 0:
            panels = {axes[0]: "below", axes[1]: "above"}
            color = colors[id(r)]
            name = rf"$\tilde\kappa$ = {r.metadata['bending']['kappa_reduced']:.3g}"
        else:
            panels, color, name = {axes[1]: "sweep"}, "black", "central force"
        for ax, phase in panels.items():
            for d, (ls, label) in _STYLE.items():
                rows = r.table[(r.table["direction"] == d) & (r.table["phase"] == phase)]
                rows = rows.sort_values("excess", key=abs)
                if not rows.empty:  # NaN (a gap in the line) where K <= 0
                    ax.plot(rows["excess"].abs(), rows["K"].where(rows["K"] > 0), ls,
                            color=color, marker=".", ms=3, label=f"{name} ({label})")
    for ax, title in zip(axes, (r"$\gamma < \gamma_c$", r"$\gamma > \gamma_c$")):
        ax.set(xscale="log", yscale="log", xlabel=r"$|\gamma - \gamma_c|$", title=title)
    axes[0].set_ylabel(r"$K$ ($\mu$ = 1)")
    axes[1].legend(fontsize=7)
    z = net["z_network"] if net.get("z") is None else net["z"]  # the target, if diluted
    fig.suptitle(f"{net['model']} W = {net['W']}, z = {z:.3g}, seed {net['seed']}; "
                 r"$\gamma_c$ of central forces", fontsize=9)
    fig.tight_layout()
    write_figure(fig, path, dpi=dpi)
    plt.close(fig)
