"""The paper's figures: plotted data, axis scales, labels and legends by W."""

from __future__ import annotations

import matplotlib
import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure
from synthetic import bending_ensemble, central_ensemble

from lmpfiber.analysis.bending import BendingScaling
from lmpfiber.analysis.bootstrap import Estimate
from lmpfiber.analysis.critical import CriticalStatistics
from lmpfiber.analysis.ensemble import SelfAveraging
from lmpfiber.analysis.figures_bending import figA13_widom
from lmpfiber.analysis.figures_critical import fig5_self_averaging, fig7_Kc, figA8_backbone
from lmpfiber.analysis.figures_scaling import fig4_collapse, fig9_collapse, figA9_windows
from lmpfiber.analysis.scaling import FiniteSizeScaling
from lmpfiber.analysis.style import save, size_colors, styled
from lmpfiber.analysis.table import load_table, samples, sweeps


@pytest.fixture(scope="module")
def table():
    return load_table(central_ensemble((16, 32), 4, seed=9))


@pytest.fixture(scope="module")
def fss(table):
    return FiniteSizeScaling(sweeps(table), 2).run(n_resamples=5).results


def _errorbar_lines(ax):
    """The data line of each errorbar container, by its label."""
    return {c.get_label(): c.lines[0] for c in ax.containers}


def test_fig9_draws_the_scaled_means_on_log_axes(fss):
    nu, f = fss.estimates["nu"].value, fss.estimates["f"].value
    fig = fig9_collapse(*fss.ensemble["dK"], nu, f)
    raw, scaled = fig.axes[:2]
    for ax in (raw, scaled):
        assert (ax.get_xscale(), ax.get_yscale()) == ("log", "log")
        assert ax.get_legend().get_title().get_text() == "W"
    assert scaled.get_xlabel() == r"$\Delta\gamma\, W^{1/\nu}$"
    assert scaled.get_ylabel() == r"$(K - K_c)\, W^{f/\nu}$"
    excess, means = fss.ensemble["dK"]
    line = _errorbar_lines(scaled)["32"]
    ok = np.isfinite(means[32].mean) & (means[32].mean > 0)
    assert line.get_xdata() == pytest.approx(excess[ok] * 32 ** (1 / nu))
    assert line.get_ydata() == pytest.approx(means[32].mean[ok] * 32 ** (f / nu))
    assert _errorbar_lines(raw)["16"].get_ydata() == pytest.approx(
        means[16].mean[np.isfinite(means[16].mean) & (means[16].mean > 0)])
    assert scaled.get_xlim()[0] < 1e-3  # the shading does not stretch the axis


def test_fig4_scales_dgamma_by_w_to_the_minus_lambda_over_nu(fss):
    nu, lam = fss.estimates["nu"].value, fss.estimates["lambda"].value
    ax = fig4_collapse(fss.means["dGamma"], nu, lam).axes[0]
    x, mean, _ = fss.means["dGamma"][16]
    line = _errorbar_lines(ax)["16"]
    assert line.get_xdata() == pytest.approx(x * 16 ** (1 / nu))
    assert line.get_ydata() == pytest.approx(mean * 16 ** (-lam / nu))
    assert ax.get_yscale() == "log"


def test_fig5_plots_the_relative_variances(table):
    sa = SelfAveraging(sweeps(table), 1.4).run(n_resamples=5).results
    crit = CriticalStatistics(samples(table)).run(n_resamples=5).results
    fig = fig5_self_averaging(sa.by_W, sa.exponents, crit.by_W, crit.var_gamma_c_exponent)
    a, b = fig.axes[:2]
    assert all(ax.get_xscale() == ax.get_yscale() == "log" for ax in (a, b))
    part = sa.by_W[sa.by_W["observable"] == "K"]
    points = [ln for ln in a.lines if ln.get_label().startswith("K:")][0]
    assert points.get_ydata() == pytest.approx(part["RV_c"].to_numpy())
    inset = a.child_axes[0]
    assert inset.get_ylabel() == r"$V(\gamma_c)$"
    assert inset.lines[0].get_ydata() == pytest.approx(crit.by_W["abs_gamma_c_var"].to_numpy())


def test_fig7_extrapolates_to_the_origin(table):
    crit = CriticalStatistics(samples(table)).run(n_resamples=5).results
    fig = fig7_Kc(samples(table), {"triangular": (crit.by_W, crit.Kc_over_rho_inf)})
    b = fig.axes[2]
    star = [c for c in b.containers if c.lines[0].get_xdata()[0] == 0.0][0]
    assert star.lines[0].get_ydata()[0] == pytest.approx(crit.Kc_over_rho_inf.value)
    assert b.get_xlabel() == "$1/W$" and b.get_xlim()[0] < 0
    hist = fig.axes[0]
    assert [t.get_text() for t in hist.get_legend().get_texts()] == ["16", "32"]


def test_figA8_and_figA9(table, fss):
    crit = CriticalStatistics(samples(table)).run(n_resamples=5).results
    ax = figA8_backbone(crit.by_W, crit.backbone_dimension).axes[0]
    assert ax.get_xscale() == "log" and ax.get_ylabel() == r"$\psi_c N_b$"
    assert ax.containers[0].lines[0].get_ydata() == pytest.approx(
        crit.by_W["psi_c_Nb_mean"].to_numpy())
    ax = figA9_windows(fss.per_curve).axes[0]
    means = fss.per_curve.groupby("W")["f_fixed"].mean().to_numpy()
    assert ax.lines[1].get_ydata() == pytest.approx(means)


def test_figA13_scales_each_curve():
    rows = sweeps(load_table(bending_ensemble(32, 3, seed=2)), bending=True)
    r = BendingScaling(rows, Estimate(0.8, 0.0), 1.4).run(n_resamples=5).results
    fig = figA13_widom(r.curves, r.per_curve, 0.8, 2.6, 1.4)
    a, b, c = fig.axes[:3]
    assert all(ax.get_yscale() == "log" for ax in (a, b, c))
    assert b.get_xlabel() == r"$\tilde\kappa / |\Delta\gamma|^{\phi}$"
    keep = np.abs(r.curves.excess) * 32 ** (1 / 1.4) >= 1
    below = r.curves.excess[keep] < 0
    kappa = r.curves.keys["kappa"].iloc[0]
    assert b.lines[0].get_xdata() == pytest.approx(
        kappa / np.abs(r.curves.excess[keep][below]) ** 2.6)


def test_style_and_save(tmp_path):
    before = matplotlib.rcParams["savefig.dpi"]
    with styled():
        assert matplotlib.rcParams["xtick.direction"] == "in"
        assert matplotlib.rcParams["savefig.dpi"] == 150
        fig = Figure()
        fig.subplots().plot([1, 2], [1, 3])
    assert matplotlib.rcParams["savefig.dpi"] == before
    assert save(fig, tmp_path, "a") == ["a.png", "a.pdf"]
    save(fig, tmp_path, "b", ("pdf",))
    assert (tmp_path / "a.pdf").read_bytes() == (tmp_path / "b.pdf").read_bytes()
    assert matplotlib.image.imread(tmp_path / "a.png").ndim == 3
    colors = size_colors([64, 16, 32])
    assert list(colors) == [16, 32, 64] and colors[16] != colors[64]
