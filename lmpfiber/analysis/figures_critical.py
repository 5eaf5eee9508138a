"""The paper's figures of critical-point statistics: Figs. 3, 4 (inset), 5, 6, 7, A3, A6, A8.

Each function returns a :class:`matplotlib.figure.Figure` drawn from analysis results (the
report saves it); axes are logarithmic where the paper's are, error bars are standard errors
over samples, legends are by system size W.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from .bootstrap import Estimate
from .ensemble import Mean
from .powerlaw import amplitude
from .report_text import pm
from .style import histograms, legend_by_size, new_figure, size_colors, styled


def _by_size(samples: pd.DataFrame, column: str) -> dict[int, np.ndarray]:
    return {int(W): part[column].to_numpy(float) for W, part in samples.groupby("W")}


def _power_line(ax, W: np.ndarray, y: np.ndarray, exponent: float, **kw) -> None:
    """A line y = A W^exponent through the geometric mean of the points."""
    amp = amplitude(W, y, exponent)
    if np.isfinite(amp):
        grid = np.geomspace(np.min(W), np.max(W), 20)
        ax.plot(grid, amp * grid ** exponent, **kw)


def distributions(ax_raw: Axes, ax_scaled: Axes, samples: pd.DataFrame, column: str,
                  xlabel: str, scale: str = "standard", exponent: float = float("nan")) -> None:
    """Histograms of ``column`` by W, and rescaled: ``"standard"`` (X - <X>)/sd(X),
    ``"mean"`` X/<X>, or ``"power"`` (X - <X>) W^(exponent/2) (V ~ W^-exponent)."""
    raw = _by_size(samples, column)
    histograms(ax_raw, raw, xlabel=xlabel)
    out = {}
    for W, v in raw.items():
        m, s = np.nanmean(v), np.nanstd(v)
        out[W] = {"standard": (v - m) / s if s > 0 else v * np.nan, "mean": v / m,
                  "power": (v - m) * W ** (exponent / 2)}[scale]
    label = {"standard": f"({xlabel} - <{xlabel}>) / sd", "mean": f"{xlabel} / <{xlabel}>",
             "power": f"({xlabel} - <{xlabel}>) $W^{{{exponent / 2:.2f}}}$"}[scale]
    histograms(ax_scaled, out, xlabel=label)
    legend_by_size(ax_raw)


def fig4_gamma_c(samples: pd.DataFrame, var_exponent: Estimate) -> Figure:
    """Fig. 4 inset: distributions of gamma_c by W, raw and rescaled with V ~ W^-b."""
    with styled():
        fig, ax = new_figure(1, 2)
        b = var_exponent.value if np.isfinite(var_exponent.value) else 2.0
        distributions(ax[0, 0], ax[0, 1], samples, "abs_gamma_c", r"$\gamma_c$", "power", b)
    return fig


def fig5_self_averaging(by_W: pd.DataFrame, exponents: dict[str, Estimate],
                        gamma_c: pd.DataFrame, var_exponent: Estimate) -> Figure:
    """Fig. 5: R_V(X) versus W at |Dgamma| W^(1/nu) ~ 1 (a, inset V(gamma_c)) and off
    criticality (b), log-log, with the fitted power laws R_V ~ W^-a."""
    labels = {"energy": "E", "sigma": r"$\sigma$", "K": "K"}
    with styled():
        fig, ax = new_figure(1, 2)
        for panel, (key, tag) in zip(ax[0], (("RV_c", "critical"), ("RV_off", "off"))):
            for i, (obs, part) in enumerate(by_W.groupby("observable", sort=False)):
                e = exponents.get(f"{obs}_{tag}", Estimate(np.nan, np.nan))
                color = f"C{i}"
                panel.plot(part["W"], part[key], "o", color=color,
                           label=f"{labels.get(obs, obs)}: a = {pm(e.value, e.error)}")
                _power_line(panel, part["W"].to_numpy(), part[key].to_numpy(), -e.value,
                            color=color, ls="--")
            panel.set(xscale="log", yscale="log", xlabel="$W$", ylabel="$R_V$")
            panel.legend()
        ax[0, 0].set_title(r"(a) at $|\Delta\gamma| W^{1/\nu} \approx 1$")
        ax[0, 1].set_title("(b) off criticality")
        inset = ax[0, 0].inset_axes([0.6, 0.62, 0.36, 0.33])
        inset.plot(gamma_c["W"], gamma_c["abs_gamma_c_var"], "s", color="k")
        _power_line(inset, gamma_c["W"].to_numpy(), gamma_c["abs_gamma_c_var"].to_numpy(),
                    -var_exponent.value, color="k", ls="--")
        inset.set(xscale="log", yscale="log", xlabel="$W$", ylabel=r"$V(\gamma_c)$")
        inset.tick_params(which="both", labelsize=6)
        for axis in (inset.xaxis, inset.yaxis):
            axis.label.set_size(7)
            axis.set_minor_formatter(NullFormatter())
    return fig


def fig7_Kc(samples: pd.DataFrame, models: dict[str, tuple[pd.DataFrame, Estimate]]) -> Figure:
    """Fig. 7: (a) K_c distributions by W, raw and as K_c/<K_c>; (b) <K_c/rho> versus 1/W of
    every model with its extrapolation c0 + c1/W to 1/W = 0."""
    with styled():
        fig, ax = new_figure(1, 3)
        distributions(ax[0, 0], ax[0, 1], samples, "K_c", "$K_c$", "mean")
        panel = ax[0, 2]
        for i, (model, (by_W, inf)) in enumerate(sorted(models.items())):
            col = "Kc_over_rho" if "Kc_over_rho_mean" in by_W else "K_c"
            x = 1.0 / by_W["W"].to_numpy(float)
            y, dy = by_W[f"{col}_mean"].to_numpy(), by_W[f"{col}_sem"].to_numpy()
            panel.errorbar(x, y, yerr=dy, fmt="o", color=f"C{i}", label=model)
            if np.isfinite(inf.value) and x.size >= 2:
                c1 = np.polyfit(x, y, 1)[0]
                grid = np.linspace(0, x.max(), 20)
                panel.plot(grid, inf.value + c1 * grid, "--", color=f"C{i}")
                panel.errorbar([0.0], [inf.value], yerr=[inf.error], fmt="*", ms=9,
                               color=f"C{i}")
        lo, hi = panel.get_xlim()
        panel.set(xlabel="$1/W$", ylabel=r"$K_c/\rho$", xlim=(-0.04 * hi, hi))
        panel.legend()
    return fig


def fig_vs_connectivity(by_z: pd.DataFrame, column: str, ylabel: str,
                        inset: tuple[str, str] | None = None) -> Figure:
    """Figs. 6 (K_c versus z, inset psi_c) and A3 (gamma_c versus z): means by W."""
    colors = size_colors(by_z["W"])
    with styled():
        fig, ax = new_figure()
        panels = [(ax[0, 0], column, ylabel)]
        if inset and f"{inset[0]}_mean" in by_z:
            panels.append((ax[0, 0].inset_axes([0.6, 0.6, 0.36, 0.35]), *inset))
        for panel, col, label in panels:
            for W, part in by_z.groupby("W"):
                panel.errorbar(part["z"], part[f"{col}_mean"], yerr=part[f"{col}_sem"],
                               fmt="o-", color=colors[W], label=str(W))
            panel.set(xlabel="$z$", ylabel=label)
        legend_by_size(ax[0, 0])
    return fig


def figA6_psi_c(samples: pd.DataFrame) -> Figure:
    """Fig. A6: distributions of the critical participation ratio psi_c by W."""
    with styled():
        fig, ax = new_figure(1, 2)
        distributions(ax[0, 0], ax[0, 1], samples, "psi_c", r"$\psi_c$", "standard")
    return fig


def figA8_backbone(by_W: pd.DataFrame, dimension: Estimate) -> Figure:
    """Fig. A8: <psi_c N_b> versus W, log-log, with the fit ~ W^(d_f)."""
    with styled():
        fig, ax = new_figure()
        a = ax[0, 0]
        a.errorbar(by_W["W"], by_W["psi_c_Nb_mean"], yerr=by_W["psi_c_Nb_sem"], fmt="o",
                   color="k", label=rf"$d_f$ = {pm(dimension.value, dimension.error)}")
        _power_line(a, by_W["W"].to_numpy(), by_W["psi_c_Nb_mean"].to_numpy(),
                    dimension.value, color="k", ls="--")
        a.set(xscale="log", yscale="log", xlabel="$W$", ylabel=r"$\psi_c N_b$")
        a.legend()
    return fig


def fig3_participation(excess: np.ndarray, means: dict[int, Mean]) -> Figure:
    """Fig. 3b, as an ensemble: <psi> versus Dgamma by W (log Dgamma)."""
    colors = size_colors(means)
    with styled():
        fig, ax = new_figure()
        a = ax[0, 0]
        for W, m in sorted(means.items()):
            a.errorbar(excess, m.mean, yerr=m.sem, fmt=".-", color=colors[W], label=str(W))
        a.set(xscale="log", xlabel=r"$\gamma - \gamma_c$", ylabel=r"$\langle\psi\rangle$",
              ylim=(0, 1.02))
        legend_by_size(a)
    return fig
