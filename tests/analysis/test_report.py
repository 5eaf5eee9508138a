"""``report()``: summary keys and values, report.md, figures, determinism, missing columns."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from synthetic import bending_ensemble, central_ensemble

from lmpfiber.analysis.pipeline import Options, analyze
from lmpfiber.analysis.report import report
from lmpfiber.analysis.report_text import pm

REQUIRED = ("f", "f_err", "nu", "nu_err", "lambda", "lambda_err", "phi", "phi_err",
            "Kc_over_rho_inf", "gamma_c_mean_by_W", "RV_gamma_c_by_W", "collapse_quality")
ALL_FIGURES = ["fig2_ensemble_curves", "fig3_participation", "fig4_nonaffinity_collapse",
               "fig4_inset_gamma_c_distribution", "fig5_self_averaging", "fig7_Kc",
               "fig8_f_distribution", "fig9_stiffness_collapse", "figA4_force_moments",
               "figA5_nonaffinity", "figA6_psi_c_distribution", "figA8_backbone",
               "figA9_f_windows", "figA13_widom"]
VALIDATION = Path(__file__).parents[2] / "benchmarks" / "results" / "validation"


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    out = tmp_path_factory.mktemp("full")
    table = pd.concat([central_ensemble((16, 32), 4, seed=21),
                       bending_ensemble(32, 3, seed=22)], ignore_index=True)
    return report(table, out, Options(n_bootstrap=10)), out, table


def test_summary_holds_every_required_key_and_the_fitted_values(full):
    s, out, table = full
    assert set(REQUIRED) <= set(s)
    assert json.loads((out / "summary.json").read_text()) == s
    assert s["f"] == pytest.approx(0.8, abs=0.02) and s["nu"] == pytest.approx(1.4, abs=0.1)
    assert s["lambda"] == pytest.approx(1.8, abs=0.3) and s["phi"] == pytest.approx(2.6, abs=0.1)
    assert 0 < s["f_err"] < 0.05 and 0 < s["phi_err"] < 0.1
    assert set(s["collapse_quality"]) == {"K", "dGamma", "widom"}
    central = table[(table["kappa"] == 0) & (table["W"] == 16)]
    per = central.groupby(["seed", "direction"])["gamma_c"].first().abs()
    assert s["gamma_c_mean_by_W"]["16"] == pytest.approx(per.mean())
    assert s["RV_gamma_c_by_W"]["16"] == pytest.approx(per.var(ddof=0) / per.mean() ** 2)
    assert s["system"] == {"model": "triangular", "dim": 2, "z": 3.3}
    assert s["nu_source"] == "collapse" and s["notes"] == []


def test_every_figure_the_data_allow_is_written(full):
    s, out, _ = full
    assert s["figures"] == ALL_FIGURES  # no z scan: no Figs. 6 and A3
    for stem in ALL_FIGURES:
        assert (out / f"{stem}.pdf").read_bytes()[:4] == b"%PDF"
        assert (out / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"


def test_report_md_sets_each_value_beside_the_paper(full):
    s, out, _ = full
    text = (out / "report.md").read_text()
    row = next(r for r in s["comparison"] if r["key"] == "f")
    assert row["paper"] == 0.79 and row["paper_error"] == 0.07
    assert row["difference"] == pytest.approx((s["f"] - 0.79) / math.hypot(s["f_err"], 0.07))
    assert f"| {pm(s['f'], s['f_err'])} | 0.790 ± 0.070 | {row['difference']:+.1f} |" in text
    phi = next(r for r in s["comparison"] if r["key"] == "phi")
    assert "Fig. A13" in phi["source"] and phi["paper"] == 2.64
    for stem in ALL_FIGURES:
        assert f"![{stem}]({stem}.png)" in text
    assert "## Notes" in text and "timestamp" not in text


def test_missing_columns_are_skipped_and_the_same_table_gives_the_same_bytes(tmp_path):
    table = central_ensemble((16, 32), 3, seed=24).drop(columns=["dGamma", "M1", "M2", "M3",
                                                                 "psi", "n_bonds"])
    table.to_parquet(tmp_path / "t.parquet")
    opt = Options(n_bootstrap=10, formats=("png",))
    s = report(table, tmp_path / "a", opt)
    assert report(tmp_path / "t.parquet", tmp_path / "b", opt) == s
    for name in ("report.md", "summary.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert s["lambda"] is None and s["phi"] is None and s["q1"] is None
    assert s["f"] == pytest.approx(0.8, abs=0.03)
    assert set(s["collapse_quality"]) == {"K"}
    assert not {"fig4_nonaffinity_collapse", "figA4_force_moments", "figA5_nonaffinity",
                "figA6_psi_c_distribution", "figA8_backbone", "figA13_widom"} & set(s["figures"])
    assert any("dGamma" in n and "M1" in n for n in s["notes"])
    assert any("bend-stabilized" in n for n in s["notes"])
    assert not list((tmp_path / "a").glob("*.pdf"))


def test_the_validation_ensemble_of_the_repository(tmp_path):
    """W = 50, 10 seeds (benchmarks/results/validation): critical strains and K_c only."""
    rows = [json.loads(p.read_text()) for p in sorted(VALIDATION.glob("W50_seed*.json"))]
    table = pd.DataFrame([{"model": "triangular", "dim": 2, "z": 3.3, "kappa": 0.0, "W": r["W"],
                           "seed": r["seed"], "direction": r["direction"], "rho": r["rho"],
                           "gamma_c": r["gamma_c"], "K_c": r["K_c"]} for r in rows])
    s = report(table, tmp_path, Options(n_bootstrap=20, formats=("png",)))
    gc = np.array([r["gamma_c"] for r in rows])
    assert len(rows) == 10
    assert s["gamma_c_mean_by_W"] == {"50": pytest.approx(gc.mean())}
    assert s["gamma_c_sem_by_W"]["50"] == pytest.approx(gc.std(ddof=1) / np.sqrt(10))
    assert s["Kc_over_rho_mean_by_W"]["50"] == pytest.approx(
        np.mean([r["K_c"] / r["rho"] for r in rows]))
    assert s["figures"] == ["fig4_inset_gamma_c_distribution", "fig7_Kc"]
    assert s["f"] is None and s["Kc_over_rho_inf"] is None
    assert any("one system size" in n for n in s["notes"])


def test_a_connectivity_scan_gives_figs_6_and_A3(tmp_path):
    rng = np.random.default_rng(5)
    table = pd.DataFrame([{"model": "triangular", "dim": 2, "z": z, "W": 20, "seed": s,
                           "direction": 1, "rho": 1.7, "gamma_c": 0.8 * (4.0 - z) + 0.01 * e,
                           "K_c": 0.02 * (4.0 - z)} for z in (3.0, 3.3, 3.6)
                          for s, e in enumerate(rng.standard_normal(5))])
    s = report(table, tmp_path, Options(n_bootstrap=5, formats=("png",)))
    assert {"fig6_Kc_vs_z", "figA3_gamma_c_vs_z"} <= set(s["figures"])
    assert [r["z"] for r in s["by_z"]] == [3.0, 3.3, 3.6]
    for r in s["by_z"]:
        part = table[table["z"] == r["z"]]
        assert r["abs_gamma_c_mean"] == pytest.approx(part["gamma_c"].mean())
        assert r["K_c_mean"] == pytest.approx(part["K_c"].mean())
    assert any("3 systems" in n for n in s["notes"])


def test_the_report_states_the_cost_and_code_of_its_table(tmp_path):
    """provenance: samples counted by (model, W, z, kappa, seed), the states' CPU seconds
    summed, the code digests; report.md says so; a table without them says 'unknown'."""
    table = central_ensemble((16, 32), 3, seed=5)
    table["cpu_seconds"] = 0.5
    table["code"] = np.where(table["W"] == 16, "bbb", "aaa")
    s = report(table, tmp_path / "a", Options(n_bootstrap=4, formats=("png",)))
    samples = table.groupby(["W", "seed"]).ngroups
    assert s["provenance"] == {"samples": samples, "cpu_hours": pytest.approx(
        0.5 * len(table) / 3600, rel=1e-12), "code": ["aaa", "bbb"]}
    text = (tmp_path / "a" / "report.md").read_text()
    assert f"{samples} samples, {0.5 * len(table) / 3600:.3g} CPU hours" in text
    assert "lmpfiber code aaa, bbb." in text
    bare = report(table.drop(columns=["cpu_seconds", "code"]), tmp_path / "b",
                  Options(n_bootstrap=4, formats=("png",)))
    assert bare["provenance"]["code"] == [] and bare["provenance"]["cpu_hours"] is None
    assert "CPU time unknown" in (tmp_path / "b" / "report.md").read_text()


@pytest.mark.parametrize("value, error, text", [
    (0.8951, 0.0132, "0.895 ± 0.013"), (1.25, 0.5, "1.25 ± 0.50"), (12.0, 3.0, "12.0 ± 3.0"),
    (-2.2e-16, 1.1e-16, "-2.2e-16 ± 1.1e-16"), (0.5, None, "0.5"), (None, 0.1, "—"),
    (math.nan, 0.1, "—"), (0.25, 0.0, "0.25")])
def test_values_are_written_with_the_digits_their_error_allows(value, error, text):
    assert pm(value, error) == text


def test_a_collapse_that_does_not_determine_nu_says_so():
    """The same curves labelled W = 16 and W = 32 collapse best without any W scaling: 1/nu
    runs to the bound of its search and the notes say nu is not determined."""
    small = central_ensemble((16,), 4, seed=3)
    a = analyze(pd.concat([small, small.assign(W=32)], ignore_index=True),
                Options(n_bootstrap=4, formats=("png",)))
    assert a.fss.estimates["nu"].value == pytest.approx(20.0, rel=1e-6)
    assert any(n.startswith("the collapse did not determine nu: its 1/nu = 0.05 lies on the "
                            "bound of the search (0.05, 3)") for n in a.notes)
    full = analyze(central_ensemble((16, 32), 4, seed=21), Options(n_bootstrap=4))
    assert not any("did not determine nu" in n for n in full.notes)
