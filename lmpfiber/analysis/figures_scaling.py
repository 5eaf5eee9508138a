"""The paper's figures of the critical scaling: Figs. 2, 4, 8, 9, A4, A5 and A9.

Inputs are the results of :class:`lmpfiber.analysis.scaling.FiniteSizeScaling`. Scaled axes
follow the paper: x = Dgamma W^(1/nu); (K - K_c) W^(f/nu) (Fig. 9); dGamma W^(-lambda/nu)
(Fig. 4); the finite-size-dominated region x < 1 is shaded.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .bootstrap import Estimate
from .ensemble import Mean
from .figures_critical import distributions
from .powerlaw import amplitude
from .report_text import pm
from .style import legend_by_size, new_figure, shade_finite_size, size_colors, styled

Means = dict[int, Mean]


def _curves(ax, excess: np.ndarray, means: Means, *, x_scale=None, y_scale=None) -> None:
    """Ensemble means by W, optionally scaled: x -> x W^x_scale, y -> y W^y_scale."""
    colors = size_colors(means)
    for W, m in sorted(means.items()):
        x = np.asarray(excess) * (W ** x_scale if x_scale is not None else 1.0)
        k = W ** y_scale if y_scale is not None else 1.0
        ok = np.isfinite(m.mean) & (m.mean > 0)
        sem = np.where(np.isfinite(m.sem), m.sem, 0.0)
        ax.errorbar(x[ok], m.mean[ok] * k, yerr=sem[ok] * k, fmt="o-", ms=3, lw=0.8,
                    color=colors[W], label=str(W))
    ax.set(xscale="log", yscale="log")


def _slope_guide(ax, excess: np.ndarray, means: Means, x_scale: float, y_scale: float,
                 exponent: float, label: str) -> None:
    """The power law x^exponent fitted through the scaled points with x > 1 (dashed)."""
    xs, ys = [], []
    for W, m in means.items():
        xs.append(np.asarray(excess) * W ** x_scale)
        ys.append(m.mean * W ** y_scale)
    x, y = np.concatenate(xs), np.concatenate(ys)
    amp = amplitude(x[x > 1], y[x > 1], exponent)
    if np.isfinite(amp):
        grid = np.geomspace(1.0, max(x.max(), 1.0), 10)
        ax.plot(grid, amp * grid ** exponent, "k--", lw=1, label=label, zorder=5)


def fig2_ensemble(excess: np.ndarray, means: dict[str, Means]) -> Figure:
    """Fig. 2 as an ensemble: <E>, <sigma> and <K> versus gamma - gamma_c at the largest W."""
    labels = {"energy": "$E$", "sigma": r"$\sigma$", "K": "$K$"}
    with styled():
        fig, ax = new_figure()
        a = ax[0, 0]
        for i, (col, by_W) in enumerate(means.items()):
            W = max(by_W)
            m = by_W[W]
            ok = np.isfinite(m.mean) & (m.mean > 0)
            a.errorbar(excess[ok], m.mean[ok], yerr=np.nan_to_num(m.sem[ok]), fmt=".-",
                       color=f"C{i}", label=f"{labels.get(col, col)} (W = {W})")
        a.set(xscale="log", yscale="log", xlabel=r"$\gamma - \gamma_c$",
              ylabel=r"$E$, $\sigma$, $K$ ($\mu = \ell_0 = 1$)")
        a.legend()
    return fig


def fig4_collapse(means: dict[int, tuple[np.ndarray, ...]], nu: float, lam: float) -> Figure:
    """Fig. 4: dGamma W^(-lambda/nu) versus Dgamma W^(1/nu) (coarse-grained ensemble means)."""
    with styled():
        fig, ax = new_figure()
        a = ax[0, 0]
        by_W = {W: Mean(m, s, np.ones_like(m)) for W, (x, m, s) in means.items()}
        excess = next(iter(means.values()))[0]
        _curves(a, excess, by_W, x_scale=1 / nu, y_scale=-lam / nu)
        shade_finite_size(a)
        _slope_guide(a, excess, by_W, 1 / nu, -lam / nu, -lam,
                     rf"$x^{{-\lambda}}$, $\lambda$ = {lam:.2f}")
        a.set(xlabel=r"$\Delta\gamma\, W^{1/\nu}$",
              ylabel=r"$\delta\Gamma\, W^{-\lambda/\nu}$",
              title=rf"$\nu$ = {nu:.3f}, $\lambda$ = {lam:.3f}")
        legend_by_size(a)
    return fig


def figA5_nonaffinity(excess: np.ndarray, raw: Means,
                      coarse: dict[int, tuple[np.ndarray, ...]]) -> Figure:
    """Fig. A5: (a) <dGamma> versus Dgamma by W; (b) coarse-grained by pairs of points."""
    with styled():
        fig, ax = new_figure(1, 2)
        _curves(ax[0, 0], excess, raw)
        _curves(ax[0, 1], next(iter(coarse.values()))[0],
                {W: Mean(m, s, np.ones_like(m)) for W, (x, m, s) in coarse.items()})
        for a, title in zip(ax[0], ("(a)", "(b) coarse-grained")):
            a.set(xlabel=r"$\gamma - \gamma_c$", ylabel=r"$\delta\Gamma$", title=title)
            legend_by_size(a)
    return fig


def fig9_collapse(excess: np.ndarray, raw: Means, nu: float, f: float) -> Figure:
    """Fig. 9: (a) <K - K_c> versus Dgamma by W; (b) (K - K_c) W^(f/nu) versus
    Dgamma W^(1/nu), finite-size-dominated x < 1 shaded."""
    with styled():
        fig, ax = new_figure(1, 2)
        _curves(ax[0, 0], excess, raw)
        ax[0, 0].set(xlabel=r"$\gamma - \gamma_c$", ylabel=r"$K - K_c$", title="(a)")
        b = ax[0, 1]
        _curves(b, excess, raw, x_scale=1 / nu, y_scale=f / nu)
        shade_finite_size(b)
        _slope_guide(b, excess, raw, 1 / nu, f / nu, f, rf"$x^f$, $f$ = {f:.2f}")
        b.set(xlabel=r"$\Delta\gamma\, W^{1/\nu}$", ylabel=r"$(K - K_c)\, W^{f/\nu}$",
              title=rf"(b) $\nu$ = {nu:.3f}, $f$ = {f:.3f}")
        for a in ax[0]:
            legend_by_size(a)
    return fig


def fig8_f(per_curve: pd.DataFrame) -> Figure:
    """Fig. 8: (a) distributions of the per-curve f (size-dependent window) by W, raw and
    standardized; (b) <f> versus 1/W, error bars the standard deviation of the samples."""
    with styled():
        fig, ax = new_figure(1, 3)
        distributions(ax[0, 0], ax[0, 1], per_curve, "f_size", "$f$", "standard")
        g = per_curve.groupby("W")["f_size"]
        ax[0, 2].errorbar(1.0 / g.mean().index.to_numpy(float), g.mean(), yerr=g.std(),
                          fmt="o", color="k")
        ax[0, 2].set(xlabel="$1/W$", ylabel=r"$\langle f\rangle$", xlim=(0, None))
    return fig


def figA9_windows(per_curve: pd.DataFrame) -> Figure:
    """Fig. A9: <f> versus W in the size-dependent window 1 < Dgamma W^(1/nu) < 30 and in the
    fixed window 0.055-1.0, shaded by the standard deviation of the samples."""
    with styled():
        fig, ax = new_figure()
        a = ax[0, 0]
        for col, color, label in (("f_size", "C0", r"$1 < |\Delta\gamma| W^{1/\nu} < 30$"),
                                  ("f_fixed", "C1", r"$\Delta\gamma$ = 0.055 - 1.0")):
            g = per_curve.groupby("W")[col]
            W, mean, sd = g.mean().index.to_numpy(float), g.mean().to_numpy(), g.std().to_numpy()
            a.plot(W, mean, "o-", color=color, label=label)
            a.fill_between(W, mean - sd, mean + sd, color=color, alpha=0.2, lw=0)
        a.set(xscale="log", xlabel="$W$", ylabel="$f$")
        a.legend()
    return fig


def figA4_moments(ensemble: dict[str, tuple[np.ndarray, Means]],
                  q: dict[str, Estimate]) -> Figure:
    """Fig. A4: <M_k> versus gamma - gamma_c (largest W), log-log, fitted q_k in the legend."""
    with styled():
        fig, ax = new_figure()
        a = ax[0, 0]
        for i, (col, (excess, by_W)) in enumerate(sorted(ensemble.items())):
            W = max(by_W)
            m = by_W[W].mean
            e = q.get(f"q{col[1:]}", Estimate(np.nan, np.nan))
            a.plot(excess, m, "o", ms=3, color=f"C{i}",
                   label=rf"$M_{col[1:]}$: $q$ = {pm(e.value, e.error)}")
            amp = amplitude(excess, m, e.value)
            if np.isfinite(amp):
                a.plot(excess, amp * excess ** e.value, "--", color=f"C{i}", lw=0.8)
        a.set(xscale="log", yscale="log", xlabel=r"$\gamma - \gamma_c$", ylabel="$M_k$",
              title=f"W = {W}")
        a.legend()
    return fig
