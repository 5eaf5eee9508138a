"""Which of the paper's figures the analysis results allow, drawn in the paper's order.

:func:`draw_figures` yields (file stem, Figure) pairs; the stem starts with the paper's figure
number (``fig5_self_averaging``).
"""

from __future__ import annotations

from typing import Callable, Iterator

import numpy as np
from matplotlib.figure import Figure
from MDAnalysis.analysis.results import Results

from .bootstrap import Estimate
from .figures_bending import figA13_widom
from .figures_critical import (fig3_participation, fig4_gamma_c, fig5_self_averaging, fig7_Kc,
                               fig_vs_connectivity, figA6_psi_c, figA8_backbone)
from .figures_scaling import (fig2_ensemble, fig4_collapse, fig8_f, fig9_collapse,
                              figA4_moments, figA5_nonaffinity, figA9_windows)

NAN = Estimate(float("nan"), float("nan"))


def _est(a: Results, name: str) -> Estimate:
    return a.fss.estimates.get(name, NAN) if a.fss is not None else NAN


def _has(frame, column: str) -> bool:
    return column in frame and np.isfinite(frame[column].to_numpy(float)).any()


def _fig2(a):
    means = {c: a.sweep_means[c] for c in ("energy", "sigma", "K") if c in a.sweep_means}
    if means:
        excess = next(iter(means.values()))[0]
        return fig2_ensemble(excess, {c: m for c, (_, m) in means.items()})


def _fig3(a):
    if "psi" in a.sweep_means:
        return fig3_participation(*a.sweep_means["psi"])


def _fig4(a):
    nu, lam = _est(a, "nu").value, _est(a, "lambda").value
    if np.isfinite(nu) and np.isfinite(lam) and "dGamma" in a.fss.means:
        return fig4_collapse(a.fss.means["dGamma"], nu, lam)


def _fig4_inset(a):
    if a.samples["W"].size >= 2:
        return fig4_gamma_c(a.samples, a.critical["var_gamma_c_exponent"])


def _fig5(a):
    if a.self_averaging is not None and not a.self_averaging.by_W.empty:
        return fig5_self_averaging(a.self_averaging.by_W, a.self_averaging.exponents,
                                   a.critical.by_W, a.critical["var_gamma_c_exponent"])


def _fig6(a):
    if not a.by_z.empty and "K_c_mean" in a.by_z:
        return fig_vs_connectivity(a.by_z, "K_c", "$K_c$", ("psi_c", r"$\psi_c$"))


def _fig7(a):
    if _has(a.samples, "K_c") and a.models:
        return fig7_Kc(a.samples, a.models)


def _fig8(a):
    per = a.fss.get("per_curve") if a.fss is not None else None
    if per is not None and _has(per, "f_size"):
        return fig8_f(per)


def _fig9(a):
    nu, f = _est(a, "nu").value, _est(a, "f").value
    if np.isfinite(nu) and np.isfinite(f) and "dK" in a.fss.ensemble:
        return fig9_collapse(*a.fss.ensemble["dK"], nu, f)


def _figA3(a):
    if not a.by_z.empty:
        return fig_vs_connectivity(a.by_z, "abs_gamma_c", r"$\gamma_c$")


def _figA4(a):
    moments = {c: v for c, v in (a.fss.ensemble.items() if a.fss is not None else [])
               if c.startswith("M")}
    if moments:
        return figA4_moments(moments, a.fss.estimates)


def _figA5(a):
    if a.fss is not None and "dGamma" in a.fss.ensemble:
        return figA5_nonaffinity(*a.fss.ensemble["dGamma"], a.fss.means["dGamma"])


def _figA6(a):
    if _has(a.samples, "psi_c"):
        return figA6_psi_c(a.samples)


def _figA8(a):
    if "psi_c_Nb_mean" in a.critical.by_W and a.samples["W"].nunique() >= 2:
        return figA8_backbone(a.critical.by_W, a.critical["backbone_dimension"])


def _figA9(a):
    per = a.fss.get("per_curve") if a.fss is not None else None
    if per is not None and _has(per, "f_size"):
        return figA9_windows(per)


def _figA13(a):
    if a.bending is not None:
        b = a.bending
        return figA13_widom(b.curves, b.per_curve, _est(a, "f").value, b.phi.value,
                            _est(a, "nu").value)


#: File stem and builder of every figure, in the paper's order.
FIGURES: tuple[tuple[str, Callable[[Results], Figure | None]], ...] = (
    ("fig2_ensemble_curves", _fig2), ("fig3_participation", _fig3),
    ("fig4_nonaffinity_collapse", _fig4), ("fig4_inset_gamma_c_distribution", _fig4_inset),
    ("fig5_self_averaging", _fig5), ("fig6_Kc_vs_z", _fig6), ("fig7_Kc", _fig7),
    ("fig8_f_distribution", _fig8), ("fig9_stiffness_collapse", _fig9),
    ("figA3_gamma_c_vs_z", _figA3), ("figA4_force_moments", _figA4),
    ("figA5_nonaffinity", _figA5), ("figA6_psi_c_distribution", _figA6),
    ("figA8_backbone", _figA8), ("figA9_f_windows", _figA9), ("figA13_widom", _figA13),
)


def draw_figures(a: Results) -> Iterator[tuple[str, Figure]]:
    """(stem, Figure) of every figure the results allow."""
    for stem, build in FIGURES:
        fig = build(a)
        if fig is not None:
            yield stem, fig
