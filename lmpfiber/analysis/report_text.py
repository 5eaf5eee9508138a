"""The text of ``report.md``: the values table, a paragraph per figure, the notes.

Everything is built from the summary dict alone, so the text is as deterministic as the
summary. Values are written as value ± error with the error rounded to two significant
digits; the difference to the paper is in units of the combined error.
"""

from __future__ import annotations

import math
from typing import Callable

#: Summary keys of the values table and their description, in order.
COMPARED: tuple[tuple[str, str], ...] = (
    ("f", "f: mean of per-curve fits of K - K_c in 1 < Dgamma W^(1/nu) < 30"),
    ("f_hyperscaling", "f: the same, in the window of nu = (f + 2)/d (the paper's way)"),
    ("f_ensemble", "f: fit of the ensemble mean of K - K_c in the same window"),
    ("f_collapse", "f: W exponent f/nu of the K - K_c collapse, times nu"),
    ("nu", "nu: collapse of K - K_c and dGamma (or hyperscaling, see nu_source)"),
    ("nu_hyperscaling", "nu: (f + 2)/d, self-consistent with the f of its window"),
    ("lambda", "lambda: W exponent lambda/nu of the dGamma collapse, times nu"),
    ("phi", "phi: f - slope of K below gamma_c per curve (ensemble f)"),
    ("phi_own_f", "phi: the same with each sample's own f"),
    ("phi_collapse", "phi: Widom collapse of the ensemble means below gamma_c"),
    ("hyperscaling_f", "f - (d nu - 2): hyperscaling, 0 if it holds"),
    ("hyperscaling_lambda", "lambda - (phi - f): 0 if it holds"),
    ("q1", "q_1: M_1 ~ Dgamma^q_1 in the critical window"),
    ("q2", "q_2: M_2 ~ Dgamma^q_2"),
    ("q3", "q_3: M_3 ~ Dgamma^q_3"),
    ("var_gamma_c_exponent", "b: V(gamma_c) ~ W^-b"),
    ("RV_energy_critical", "a: R_V(E) ~ W^-a at Dgamma W^(1/nu) ~ 1"),
    ("RV_sigma_critical", "a: R_V(sigma) ~ W^-a at Dgamma W^(1/nu) ~ 1"),
    ("RV_K_critical", "a: R_V(K) ~ W^-a at Dgamma W^(1/nu) ~ 1"),
    ("RV_energy_off", "a: R_V(E) ~ W^-a off criticality"),
    ("RV_sigma_off", "a: R_V(sigma) ~ W^-a off criticality"),
    ("RV_K_off", "a: R_V(K) ~ W^-a off criticality"),
    ("Kc_over_rho_inf", "<K_c / rho> extrapolated to 1/W -> 0"),
    ("Kc_inf", "<K_c> extrapolated to 1/W -> 0"),
    ("backbone_dimension", "d_f: <psi_c N_b> ~ W^d_f"),
    ("gamma_c_mean_W20", "<gamma_c> at W = 20"),
    ("K_c_mean_W20", "<K_c> at W = 20"),
)

#: How nu was found, in words.
NU_SOURCE = {"collapse": "fitted by the collapse", "fixed": "fixed by the user",
             "hyperscaling": "from hyperscaling, (f + 2)/d, self-consistent with f",
             "none": "not determined (no sweeps)"}

#: Figures of the paper that a table of states cannot give, and where they come from.
NOT_FROM_TABLE = ("Figs. 1 (a schematic), A1 (network pictures: `lmpfiber draw`), A2 (bond "
                  "lengths of the networks), A7 (one sample: `lmpfiber plot`) and A11-A12 "
                  "(choices of K_c) are not drawn from a table of states; Fig. A10 is Fig. 9 "
                  "of a 3D table.")


def pm(value, error) -> str:
    """``value ± error``, the error to two significant digits (``—`` for a missing value;
    both in exponent notation when the error is below 1e-6)."""
    if value is None or not math.isfinite(value):
        return "—"
    if error is None or not math.isfinite(error) or error <= 0:
        return f"{value:.4g}"
    digits = max(0, 1 - int(math.floor(math.log10(error))))
    if digits > 6:  # an error far below the value's scale: two significant digits each
        return f"{value:.2g} ± {error:.2g}"
    return f"{value:.{digits}f} ± {error:.{digits}f}"


def _row(r: dict) -> str:
    paper = "—" if r["paper"] is None else pm(r["paper"], r["paper_error"])
    diff = r["difference"]
    diff = "—" if diff is None or not math.isfinite(diff) else f"{diff:+.1f}"
    return f"| {r['quantity']} | {pm(r['value'], r['error'])} | {paper} | {diff} | {r['source']} |"


def values_table(s: dict) -> str:
    """The markdown table of fitted and published values."""
    head = ("| quantity | this table | paper | difference (combined errors) | paper source |\n"
            "|---|---|---|---|---|")
    return "\n".join([head] + [_row(r) for r in s["comparison"]])


def _cell(s: dict, key: str, W: str) -> str:
    d = s.get(f"{key}_mean_by_W", {})
    return pm(d.get(W), s.get(f"{key}_sem_by_W", {}).get(W)) if W in d else "—"


def _g(value) -> str:
    return "—" if value is None else f"{value:.3g}"


def by_size_table(s: dict) -> str:
    """The markdown table of the critical point by W (means with standard errors)."""
    lines = ["| W | curves | seeds | <gamma_c> | V(gamma_c) | R_V(gamma_c) | <K_c> | "
             "<K_c / rho> | <psi_c> |", "|---|---|---|---|---|---|---|---|---|"]
    for W, n in s["n_curves_by_W"].items():
        lines.append(f"| {W} | {n} | {s['n_seeds_by_W'][W]} | {_cell(s, 'gamma_c', W)} | "
                     f"{_g(s['gamma_c_var_by_W'].get(W))} | {_g(s['RV_gamma_c_by_W'].get(W))} "
                     f"| {_cell(s, 'Kc', W)} | {_cell(s, 'Kc_over_rho', W)} | "
                     f"{_cell(s, 'psi_c', W)} |")
    return "\n".join(lines)


def _val(s: dict, key: str) -> str:
    return pm(s.get(key), s.get(f"{key}_err"))


def _by_W(d: dict, fmt: str = "{:.4g}") -> str:
    return ", ".join(f"W = {W}: " + ("—" if v is None else fmt.format(v)) for W, v in d.items())


def _quality(s: dict, key: str) -> str:
    q = s["collapse_quality"].get(key)
    return "—" if q is None else f"{q:.3g}"


PARAGRAPHS: dict[str, tuple[str, Callable[[dict], str]]] = {
    "fig2_ensemble_curves": ("Fig. 2: E, sigma, K versus gamma - gamma_c", lambda s: (
        "Ensemble means at equal excess strain (per-sample gamma_c) at the largest W; the paper "
        "shows one sample. E and sigma vanish as Dgamma -> 0 while K tends to K_c.")),
    "fig3_participation": ("Fig. 3b: participation ratio", lambda s: (
        "<psi> versus Dgamma by W (the paper shows one sample, psi_c ~ 0.5). Mean psi_c: "
        f"{_by_W(s['psi_c_mean_by_W'], '{:.3f}')}.")),
    "fig4_nonaffinity_collapse": ("Fig. 4: collapse of dGamma", lambda s: (
        "dGamma W^(-lambda/nu) versus Dgamma W^(1/nu) of the ensemble means, coarse-grained by "
        "pairs of points (Fig. A5b), fitted jointly with the K - K_c collapse by minimizing "
        f"the Houdayer-Hartmann quality: nu = {_val(s, 'nu')}, lambda = {_val(s, 'lambda')}, "
        f"S = {_quality(s, 'dGamma')} (S ~ 1: collapse within the errors). The paper takes nu "
        "from hyperscaling; here it is fitted.")),
    "fig4_inset_gamma_c_distribution": ("Fig. 4 inset: distributions of gamma_c", lambda s: (
        "Histograms of |gamma_c| by W and rescaled as (gamma_c - <gamma_c>) W^(b/2) with "
        f"V(gamma_c) ~ W^-b, b = {_val(s, 'var_gamma_c_exponent')}. <gamma_c>: "
        f"{_by_W(s['gamma_c_mean_by_W'])}.")),
    "fig5_self_averaging": ("Fig. 5: self-averaging", lambda s: (
        "R_V = V/<X>^2 of E, sigma, K over the samples of each W, (a) at the bin nearest "
        "|Dgamma| = W^(-1/nu) and (b) off criticality, with R_V ~ W^-a fitted (legend). The "
        "paper finds weak self-averaging at gamma_c (a close to f/nu) and strong off it "
        f"(a = d). R_V(gamma_c): {_by_W(s['RV_gamma_c_by_W'], '{:.3g}')}.")),
    "fig6_Kc_vs_z": ("Fig. 6: K_c versus z", lambda s: (
        "Mean K_c by connectivity and W, inset the mean psi_c.")),
    "fig7_Kc": ("Fig. 7: the modulus discontinuity", lambda s: (
        "(a) K_c distributions by W, raw and as K_c/<K_c>; (b) <K_c/rho> versus 1/W per model "
        "with the fit c0 + c1/W, c0 (star) = "
        f"{_val(s, 'Kc_over_rho_inf')} for the analysed system (paper: of order 0.01).")),
    "fig8_f_distribution": ("Fig. 8: distributions of f", lambda s: (
        "Per-curve f in the size-dependent window (own K_c and gamma_c), by W, raw and "
        f"standardized; <f> versus 1/W with the sample standard deviation. f = {_val(s, 'f')}.")),
    "fig9_stiffness_collapse": ("Fig. 9: finite-size scaling of K - K_c", lambda s: (
        "(a) <K - K_c> by W; (b) (K - K_c) W^(f/nu) versus Dgamma W^(1/nu), shaded where "
        f"finite-size dominated (x < 1). Collapse: f = {_val(s, 'f_collapse')}, nu = "
        f"{_val(s, 'nu')}, S = {_quality(s, 'K')}; the axes use the window f = {_val(s, 'f')}.")),
    "figA3_gamma_c_vs_z": ("Fig. A3: gamma_c versus z", lambda s: (
        "Mean |gamma_c| by connectivity and W.")),
    "figA4_force_moments": ("Fig. A4: force moments", lambda s: (
        f"<M_k> at the largest W with q_1 = {_val(s, 'q1')}, q_2 = {_val(s, 'q2')}, q_3 = "
        f"{_val(s, 'q3')}, fitted to the ensemble means of all W in the critical window.")),
    "figA5_nonaffinity": ("Fig. A5: differential nonaffinity", lambda s: (
        "<dGamma> versus Dgamma by W, raw (a) and coarse-grained by pairs of points (b).")),
    "figA6_psi_c_distribution": ("Fig. A6: distributions of psi_c", lambda s: (
        "Histograms of psi_c by W, raw and standardized.")),
    "figA8_backbone": ("Fig. A8: mass of the tensional backbone", lambda s: (
        f"<psi_c N_b> versus W: d_f = {_val(s, 'backbone_dimension')} (paper: 2).")),
    "figA9_f_windows": ("Fig. A9: f in two windows", lambda s: (
        "<f> by W in the size-dependent window (no trend expected) and in the fixed window "
        "0.055-1.0 (a finite-size trend); shading: sample standard deviation.")),
    "figA13_widom": ("Fig. A13: bend-stabilized networks", lambda s: (
        f"phi = {_val(s, 'phi')} (ensemble f), {_val(s, 'phi_own_f')} (own f), "
        f"{_val(s, 'phi_collapse')} (Widom collapse, S = {_quality(s, 'widom')}); "
        "finite-size-dominated points left out.")),
}


def _cost(p: dict) -> list[str]:
    """The provenance sentence (and a blank line), or nothing for a table without one."""
    if not p:
        return []
    hours = p["cpu_hours"]
    known = hours is not None and math.isfinite(hours)
    cpu = f"{hours:.3g} CPU hours" if known else "CPU time unknown"
    code = ", ".join(p["code"]) or "unknown"
    return [f"{p['samples']} samples, {cpu} (the states' relaxations and observables); "
            f"lmpfiber code {code}.", ""]


def markdown(s: dict) -> str:
    """The whole ``report.md`` from the summary ``s``."""
    sys_ = s["system"]
    sizes = ", ".join(f"{W} ({n} seeds)" for W, n in s["n_seeds_by_W"].items())
    lines = ["# lmpfiber report", "",
             f"System analysed: model {sys_['model']}, d = {sys_['dim']}, z = {sys_['z']}; "
             f"sizes W: {sizes}. Table digest {s['table_digest']}. Errors: bootstrap over "
             f"seeds within each W ({s['bootstrap']['n_resamples']} resamples, seed "
             f"{s['bootstrap']['seed']}); nu {NU_SOURCE[s['nu_source']]}.", "",
             *_cost(s.get("provenance", {})),
             "## Critical point by size", "", by_size_table(s), "",
             "## Fitted values", "", values_table(s), "",
             "The paper's f error is the standard deviation of its samples (Fig. 8b); ours are "
             "standard errors. Where the paper gives no error the difference is in units of "
             "ours alone.", "", "## Figures", ""]
    for stem in s["figures"]:
        title, text = PARAGRAPHS[stem]
        lines += [f"### {title}", "", f"![{stem}]({stem}.png)", "", text(s), ""]
    lines += ["## Notes", ""] + [f"- {n}" for n in s["notes"] + [NOT_FROM_TABLE]]
    return "\n".join(lines) + "\n"
