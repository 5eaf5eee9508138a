"""The figures of sample records by what they plot: the arrays of every line, the axis
scales, labels and styles (records made by hand, no engine)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from lmpfiber.analysis.sample_plots import plot_bending, plot_record
from lmpfiber.errors import ParameterError
from lmpfiber.records import Record

NETWORK = {"model": "triangular", "W": 8, "z": 3.3, "z_network": 3.31, "seed": 5, "dim": 2}
GAMMA_C = {1: 0.28, -1: -0.31}


def sample_table(component: str = "sigma_xy") -> pd.DataFrame:
    """An initial row, then per direction bracketing and bisection trials and a sweep of
    three points, every value distinct."""
    rows = [{"direction": 0, "phase": "initial", "gamma": 0.0, "gamma_c": np.nan,
             "excess": np.nan, "energy": 0.0, component: 0.0, "K": np.nan, "psi": 0.9}]
    for d, gc in GAMMA_C.items():
        trials = [("bracketing", 0.1), ("bracketing", 0.2), ("bracketing", 0.35),
                  ("bisection", 0.3), ("bisection", 0.25)]
        for k, (phase, g) in enumerate(trials):
            rows.append({"direction": d, "phase": phase, "gamma": d * g, "gamma_c": gc,
                         "excess": np.nan, "energy": 1e-9 * k, component: d * 1e-10 * k,
                         "K": np.nan, "psi": 0.5 + 0.05 * k})
        for k, excess in enumerate([1e-3, 1e-2, 1e-1]):
            rows.append({"direction": d, "phase": "sweep", "gamma": gc + d * excess,
                         "gamma_c": gc, "excess": excess, "energy": (2 + d) * 1e-5 * 10 ** k,
                         component: d * (3 + d) * 1e-4 * 10 ** k, "K": (5 + d) * 1e-2 * (k + 1),
                         "psi": 0.2 - 0.01 * k * d})
    return pd.DataFrame(rows)


def test_record_figure_plots_the_sweep_and_psi(tmp_path, saved_figures):
    table = sample_table()
    plot_record(Record(table, {"network": NETWORK}), tmp_path / "s.png", dpi=20)
    assert (tmp_path / "s.png").stat().st_size > 0
    (fig,) = saved_figures
    left, right = fig.axes[:2]
    assert (left.get_xscale(), left.get_yscale()) == ("log", "log")
    assert left.get_xlabel() == r"$\gamma - \gamma_c$"
    assert left.get_ylabel() == r"$E$, $|\sigma|$, $K$ ($\mu$ = 1)"
    assert len(left.lines) == 6 and len(right.lines) == 4
    for n, (d, ls, name) in enumerate([(1, "-", "positive"), (-1, "--", "negative")]):
        sweep = table[(table["direction"] == d) & (table["phase"] == "sweep")]
        for line, column, color, label in zip(left.lines[3 * n: 3 * n + 3],
                                              ("energy", "sigma_xy", "K"), ("C0", "C1", "C2"),
                                              ("E", r"|$\sigma$|", "K")):
            np.testing.assert_array_equal(line.get_xdata(), sweep["excess"])
            np.testing.assert_array_equal(line.get_ydata(), sweep[column].abs())
            assert line.get_linestyle() == ls and line.get_color() == color
            assert line.get_label() == f"{label} ({name})"
        psi, gamma_c = right.lines[2 * n: 2 * n + 2]
        rows = table[table["direction"] == d]
        order = np.argsort(rows["gamma"].abs().to_numpy(), kind="stable")
        np.testing.assert_array_equal(psi.get_xdata(), rows["gamma"].abs().to_numpy()[order])
        np.testing.assert_array_equal(psi.get_ydata(), rows["psi"].to_numpy()[order])
        assert psi.get_linestyle() == ls and psi.get_label() == f"{name} shear"
        np.testing.assert_array_equal(gamma_c.get_xdata(), [abs(GAMMA_C[d])] * 2)
    assert right.get_xlabel() == r"$|\gamma|$"
    assert right.get_ylabel() == r"participation ratio $\psi$"
    assert right.get_ylim() == pytest.approx((-0.02, 1.02))
    assert right.get_xscale() == "linear"


def test_record_figure_of_a_3d_sample_plots_sigma_xz(tmp_path, saved_figures):
    table = sample_table("sigma_xz").assign(sigma_xy=0.0)
    plot_record(Record(table, {"network": {**NETWORK, "dim": 3}}), tmp_path / "s.png", dpi=20)
    sigma = saved_figures[0].axes[0].lines[1]
    sweep = table[(table["direction"] == 1) & (table["phase"] == "sweep")]
    np.testing.assert_array_equal(sigma.get_ydata(), sweep["sigma_xz"].abs())


def test_record_figure_of_one_direction(tmp_path, saved_figures):
    table = sample_table()
    plot_record(Record(table[table["direction"] != -1], {"network": NETWORK}),
                tmp_path / "s.png", dpi=20)
    left, right = saved_figures[0].axes[:2]
    assert len(left.lines) == 3 and len(right.lines) == 2
    assert {line.get_linestyle() for line in left.lines} == {"-"}


def bending_record(kappa: float, k_scale: float) -> Record:
    rows = []
    for d in (1, -1):
        for phase, sign in (("below", -1), ("above", 1)):
            for excess in (-0.1, 0.001, 0.01, -0.001) if phase == "below" else (0.1, 0.001):
                # a K <= 0 below (a mechanical instability) and unsorted excess
                k = -1.0 if excess == -0.001 else k_scale * abs(excess) ** 0.5 * (2 + d)
                rows.append({"direction": d, "phase": phase, "excess": sign * abs(excess),
                             "K": k})
    meta = {"network": NETWORK, "bending": {"kappa": kappa, "kappa_reduced": kappa / 2}}
    return Record(pd.DataFrame(rows), meta)


def central_record() -> Record:
    rows = [{"direction": d, "phase": phase, "excess": e, "K": 0.05 + e * d}
            for d in (1, -1) for phase, e in (("bisection", np.nan), ("sweep", 0.01),
                                              ("sweep", 0.001))]
    return Record(pd.DataFrame(rows), {"network": NETWORK})


def test_bending_figure_plots_K_per_kappa_on_both_sides(tmp_path, saved_figures):
    stiff, soft, central = bending_record(1e-4, 2.0), bending_record(1e-5, 1.0), central_record()
    plot_bending([stiff, central, soft], tmp_path / "b.png", dpi=20)
    (fig,) = saved_figures
    below, above = fig.axes[:2]
    for ax, title in ((below, r"$\gamma < \gamma_c$"), (above, r"$\gamma > \gamma_c$")):
        assert (ax.get_xscale(), ax.get_yscale()) == ("log", "log")
        assert ax.get_xlabel() == r"$|\gamma - \gamma_c|$" and ax.get_title() == title
    assert below.get_ylabel() == r"$K$ ($\mu$ = 1)"
    assert fig._suptitle.get_text() == ("triangular W = 8, z = 3.3, seed 5; "
                                        r"$\gamma_c$ of central forces")
    # increasing kappa: the central-force record (above only), then soft, then stiff
    assert len(below.lines) == 4 and len(above.lines) == 6
    expected_above = [(central, "sweep"), (soft, "above"), (stiff, "above")]
    expected_below = [(soft, "below"), (stiff, "below")]
    for ax, expected in ((above, expected_above), (below, expected_below)):
        lines = iter(ax.lines)
        for rec, phase in expected:
            for d, ls in ((1, "-"), (-1, "--")):
                line = next(lines)
                rows = rec.table[(rec.table["direction"] == d) & (rec.table["phase"] == phase)]
                rows = rows.iloc[np.argsort(rows["excess"].abs().to_numpy(), kind="stable")]
                np.testing.assert_array_equal(line.get_xdata(), rows["excess"].abs())
                np.testing.assert_array_equal(line.get_ydata(),
                                              rows["K"].where(rows["K"] > 0))  # NaN gaps
                assert line.get_linestyle() == ls
                if rec is central:
                    assert line.get_color() == "black"
                    assert line.get_label().startswith("central force")
                else:
                    assert line.get_label().startswith(
                        rf"$\tilde\kappa$ = {rec.metadata['bending']['kappa_reduced']:.3g}")
    assert np.isnan(below.lines[0].get_ydata()).sum() == 1  # the K <= 0 point is left off
    colors = [tuple(above.lines[k].get_color()) for k in (2, 4)]
    assert colors[0] != colors[1]  # one colour per kappa


def test_bending_figure_names_the_measured_z_of_an_undiluted_network(tmp_path, saved_figures):
    rec = bending_record(1e-4, 1.0)
    rec = Record(rec.table, {**rec.metadata, "network": {**NETWORK, "z": None}})
    plot_bending([rec], tmp_path / "b.png", dpi=20)
    assert "z = 3.31," in saved_figures[0]._suptitle.get_text()


def test_bending_figure_refuses_records_of_two_networks(tmp_path):
    other = bending_record(1e-4, 1.0)
    other = Record(other.table, {**other.metadata, "network": {**NETWORK, "seed": 6}})
    with pytest.raises(ParameterError, match="^records: must all be of one network"):
        plot_bending([bending_record(1e-5, 1.0), other], tmp_path / "b.png", dpi=20)
    assert not (tmp_path / "b.png").exists()
