"""``lmpfiber report``: the paper's results from a table of relaxed states.

:func:`report` loads the table (:func:`lmpfiber.analysis.table.load_table`), runs every
analysis it allows (:func:`lmpfiber.analysis.pipeline.analyze`), writes one PNG and PDF per
figure (named by the paper's figure number), ``summary.json`` (machine-readable; keys are only
ever added) and ``report.md`` (every fitted value beside the published one, a paragraph per
figure, notes on what was skipped). Both text files are deterministic: the same table and
options give the same bytes (fixed bootstrap seed, no dates, no paths).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from MDAnalysis.analysis.results import Results

from ..io.atomic import write_text_atomic
from .bootstrap import Estimate
from .pipeline import Options, analyze
from .published import difference, published_for
from .report_figures import draw_figures
from .report_text import COMPARED, markdown
from .style import save
from .table import Source, load_table

NAN = Estimate(float("nan"), float("nan"))


def _mean_estimates(by_W: pd.DataFrame, column: str, key: str) -> dict[str, Estimate]:
    if f"{column}_mean" not in by_W:
        return {}
    return {f"{key}_W{int(r.W)}": Estimate(getattr(r, f"{column}_mean"),
                                           getattr(r, f"{column}_sem"))
            for r in by_W.itertuples()}


def estimates(a: Results) -> dict[str, Estimate]:
    """Every scalar result with its error, by summary key."""
    out: dict[str, Estimate] = {}
    if a.fss is not None:
        out.update(a.fss.estimates)
    crit = a.critical
    for key in ("var_gamma_c_exponent", "Kc_over_rho_inf", "Kc_inf", "backbone_dimension"):
        out[key] = crit[key]
    out.update(_mean_estimates(crit.by_W, "abs_gamma_c", "gamma_c_mean"))
    out.update(_mean_estimates(crit.by_W, "K_c", "K_c_mean"))
    if a.self_averaging is not None:
        out.update({f"RV_{k}": e for k, e in a.self_averaging.exponents.items()})
    if a.bending is not None:
        b = a.bending
        out.update(phi=b.phi, phi_collapse=b.phi_collapse, phi_own_f=b.phi_own_f)
        lam = out.get("lambda", NAN)
        out["hyperscaling_lambda"] = Estimate(lam.value - b.phi_minus_f.value,
                                              math.hypot(lam.error, b.phi_minus_f.error))
    return out


def _plain(value: Any) -> Any:
    """JSON-ready: numpy to Python, NaN/inf to None, keys to str."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Estimate):
        return _plain({"value": value.value, "error": value.error})
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _by_W(by_W: pd.DataFrame, column: str) -> dict[str, float | int]:
    if column not in by_W:
        return {}
    return {str(int(W)): v.item() if isinstance(v, np.generic) else v
            for W, v in zip(by_W["W"], by_W[column])}


def _by_z(by_z: pd.DataFrame) -> list[dict]:
    """Rows (z, W, means and standard errors of gamma_c, K_c, psi_c) of Figs. 6 and A3."""
    if by_z.empty:
        return []
    cols = [c for c in by_z.columns if c.split("_")[-1] in ("mean", "sem")
            and c.rsplit("_", 1)[0] in ("abs_gamma_c", "K_c", "psi_c")]
    return [{k: v.item() if isinstance(v, np.generic) else v for k, v in row.items()}
            for row in by_z[["z", "W", "n"] + cols].to_dict("records")]


def comparison(a: Results, est: dict[str, Estimate]) -> list[dict]:
    """Rows of the values table: each fitted value, the published one and the difference."""
    paper = published_for(a.system["model"], a.system["dim"], a.system["z"])
    rows = []
    for key, label in COMPARED:
        if key not in est and key not in paper:
            continue
        e = est.get(key, NAN)
        p = paper.get(key)
        rows.append({"key": key, "quantity": label, "value": e.value, "error": e.error,
                     "paper": None if p is None else p.value,
                     "paper_error": None if p is None else p.error,
                     "source": "" if p is None else p.source + (" (derived)" if p.derived
                                                                 else ""),
                     "difference": math.nan if p is None else difference(e.value, e.error, p)})
    return rows


def provenance(table: pd.DataFrame) -> dict[str, Any]:
    """What the table cost and which code made it: ``samples`` (model, W, seed and the
    statepoint where known), ``cpu_hours`` (the states' CPU seconds summed; NaN without a
    ``cpu_seconds`` column) and ``code`` (the lmpfiber code digests, sorted)."""
    keys = [k for k in ("statepoint", "model", "W", "z", "kappa", "seed") if k in table]
    cpu = table["cpu_seconds"].sum() / 3600 if "cpu_seconds" in table else math.nan
    code = sorted(map(str, table["code"].dropna().unique())) if "code" in table else []
    return {"samples": int(len(table[keys].drop_duplicates())), "cpu_hours": float(cpu),
            "code": code}


def summarize(a: Results, opt: Options, digest: str, figures: list[str],
              cost: dict[str, Any] | None = None) -> dict:
    """The content of ``summary.json`` (``cost``: :func:`provenance` of the table)."""
    est = estimates(a)
    s: dict[str, Any] = {"system": a.system, "systems": a.systems, "table_digest": digest,
                         "provenance": cost or {},
                         "bootstrap": {"n_resamples": opt.n_bootstrap, "seed": opt.seed},
                         "options": {"nu": opt.nu, "collapse_range": list(opt.collapse_range),
                                     "coarse": opt.coarse, "off_critical": opt.off_critical}}
    for key in ("f", "nu", "lambda", "phi", "Kc_over_rho_inf", "f_ensemble", "f_collapse",
                "phi_collapse", "phi_own_f", "q1", "q2", "q3", "var_gamma_c_exponent",
                "Kc_inf", "backbone_dimension"):
        e = est.get(key, NAN)
        s[key], s[f"{key}_err"] = e.value, e.error
    s["nu_source"] = a.fss.nu_source if a.fss is not None else "none"
    by_W = a.critical.by_W
    s["n_curves_by_W"] = _by_W(by_W, "n")
    s["n_seeds_by_W"] = _by_W(by_W, "n_seeds")
    s["gamma_c_mean_by_W"] = _by_W(by_W, "abs_gamma_c_mean")
    s["gamma_c_sem_by_W"] = _by_W(by_W, "abs_gamma_c_sem")
    s["gamma_c_var_by_W"] = _by_W(by_W, "abs_gamma_c_var")
    s["RV_gamma_c_by_W"] = _by_W(by_W, "abs_gamma_c_RV")
    for key, col in (("Kc", "K_c"), ("Kc_over_rho", "Kc_over_rho"), ("psi_c", "psi_c")):
        s[f"{key}_mean_by_W"] = _by_W(by_W, f"{col}_mean")
        s[f"{key}_sem_by_W"] = _by_W(by_W, f"{col}_sem")
    s["Kc_var_by_W"] = _by_W(by_W, "K_c_var")
    s["by_z"] = _by_z(a.by_z)
    quality = dict(a.fss.collapse_quality) if a.fss is not None else {}
    if a.bending is not None:
        quality["widom"] = a.bending.S_widom
    s["collapse_quality"] = quality
    s["f_by_W"] = {k[3:]: est[k] for k in est if k.startswith("f_W")}
    s["f_fixed_window_by_W"] = {k[9:]: est[k] for k in est if k.startswith("f_fixed_W")}
    per = a.fss.get("per_curve") if a.fss is not None else None
    s["f_sd_by_W"] = ({} if per is None or per.empty else
                      {str(W): v for W, v in per.groupby("W")["f_size"].std().items()})
    s["hyperscaling"] = {"f - (d nu - 2)": est.get("hyperscaling_f", NAN),
                         "lambda - (phi - f)": est.get("hyperscaling_lambda", NAN)}
    s["RV_exponents"] = {k[3:]: e for k, e in est.items() if k.startswith("RV_")}
    s["comparison"] = comparison(a, est)
    s["figures"], s["notes"] = figures, a.notes
    return _plain(s)


def table_digest(table: pd.DataFrame) -> str:
    """SHA-256 (16 hex digits) of the table's content (columns sorted by name)."""
    frame = table[sorted(table.columns)]
    h = hashlib.sha256(",".join(frame.columns).encode())
    h.update(pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes())
    return h.hexdigest()[:16]


def report(source: Source | list[Source], out: str | os.PathLike,
           options: Options | None = None) -> dict:
    """Write the report of ``source`` into the folder ``out``.

    Parameters
    ----------
    source
        A tidy table: DataFrame, ``.parquet``/``.csv`` file, or study store folder; or a list
        of them, analysed as one table (:func:`lmpfiber.analysis.table.load_table`).
    out
        Output folder (created): ``report.md``, ``summary.json``, ``fig*.png``/``.pdf``.
    options
        Analysis settings (:class:`lmpfiber.analysis.pipeline.Options`).

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    opt = options or Options()
    table = load_table(source)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    a = analyze(table, opt)
    figures = []
    for stem, fig in draw_figures(a):
        save(fig, folder, stem, opt.formats)
        figures.append(stem)
    summary = summarize(a, opt, table_digest(table), figures, provenance(table))
    text = json.dumps(summary, indent=2, allow_nan=False) + "\n"
    write_text_atomic(folder / "summary.json", text)
    write_text_atomic(folder / "report.md", markdown(summary))
    return summary
