"""Paper Fig. A13: bend-stabilized networks and the Widom collapse of Eq. 7.

(a) <K> versus |gamma - gamma_c| by kappa (largest W), below gamma_c dashed, above solid;
(b) every curve scaled, K / |Dgamma|^f versus kappa / |Dgamma|^phi, inset the distribution of
the per-curve phi (filled: ensemble f, open: the sample's own f); (c) the ensemble means scaled
the same way. Finite-size-dominated points, |Dgamma| W^(1/nu) < 1, are left out of (b), (c).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .ensemble import ensemble_mean
from .style import new_figure, size_colors, styled
from .table import Curves


def _scaled(excess, values, kappa, f, phi):
    ax_ = np.abs(excess)
    return kappa / ax_ ** phi, values / ax_ ** f


def figA13_widom(c: Curves, per_curve: pd.DataFrame, f: float, phi: float,
                 nu: float) -> Figure:
    """Fig. A13 from the binned K of bend-stabilized curves (``c``, keys with ``kappa`` and
    ``group`` = (kappa, W)), their per-curve phi, and the exponents f, phi, nu."""
    kappas = sorted(c.keys["kappa"].unique())
    colors = size_colors(kappas)
    W_max = int(c.keys["W"].max())
    with styled():
        fig, ax = new_figure(1, 3)
        a, b, e = ax[0]
        big = c.where(c.keys["W"].to_numpy() == W_max)
        for kappa, m in sorted(ensemble_mean(big, by="kappa").items()):
            for side, ls in ((c.excess < 0, "--"), (c.excess > 0, "-")):
                a.plot(np.abs(c.excess[side]), m.mean[side], ls, color=colors[kappa],
                       label=rf"$\tilde\kappa$ = {kappa:g}" if ls == "-" else None)
        a.set(xscale="log", yscale="log", xlabel=r"$|\gamma - \gamma_c|$", ylabel="$K$",
              title=f"(a) W = {W_max}")
        a.legend()
        for i in range(len(c.keys)):
            W, kappa = c.keys["W"].iloc[i], c.keys["kappa"].iloc[i]
            keep = np.abs(c.excess) * W ** (1 / nu) >= 1.0
            x, y = _scaled(c.excess[keep], c.values[i, keep], kappa, f, phi)
            below = c.excess[keep] < 0
            b.plot(x[below], y[below], ".", ms=2, color=colors[kappa])
            b.plot(x[~below], y[~below], "x", ms=2, color=colors[kappa])
        b.set(xscale="log", yscale="log", title=rf"(b) $f$ = {f:.2f}, $\phi$ = {phi:.2f}")
        inset = b.inset_axes([0.62, 0.08, 0.34, 0.3])
        for col, fill in (("phi", "bar"), ("phi_own_f", "step")):
            v = per_curve[col].to_numpy(float)
            if np.isfinite(v).any():
                inset.hist(v[np.isfinite(v)], bins=12, histtype=fill, color="k",
                           alpha=0.5 if fill == "bar" else 1.0)
        inset.set_xlabel(r"$\phi$", fontsize=7)
        for g, m in sorted(ensemble_mean(c, by="group").items()):
            sel = c.keys["group"] == g
            W, kappa = c.keys.loc[sel, "W"].iloc[0], c.keys.loc[sel, "kappa"].iloc[0]
            keep = np.abs(c.excess) * W ** (1 / nu) >= 1.0
            x, y = _scaled(c.excess[keep], m.mean[keep], kappa, f, phi)
            below = c.excess[keep] < 0
            e.plot(x[below], y[below], "o--", ms=3, color=colors[kappa],
                   label=rf"$\tilde\kappa$ = {kappa:g}, W = {W}")
            e.plot(x[~below], y[~below], "s-", ms=3, color=colors[kappa])
        e.set(xscale="log", yscale="log", title="(c) ensemble means")
        e.legend()
        for panel in (b, e):
            panel.set(xlabel=r"$\tilde\kappa / |\Delta\gamma|^{\phi}$",
                      ylabel=r"$K / |\Delta\gamma|^{f}$")
    return fig
