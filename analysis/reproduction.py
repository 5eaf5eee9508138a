"""The reproduction tables of docs/reproduction.md, from the committed results alone.

Reads ``results/<study>/summary.json`` (written by ``lmpfiber report``) and, for the dilution
order and gamma_c against z, ``results/<study>/table.parquet``; prints the markdown that docs/reproduction.md holds
between its ``reproduction:begin`` and ``reproduction:end`` markers (``--check``: exit 1 if
the page differs, ``--write``: replace the block).

Usage: python -m analysis.reproduction [--results results] [--check | --write]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pandas as pd
from scipy import stats

from lmpfiber.analysis.report_text import pm
from lmpfiber.analysis.table import load_table, samples

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reproduction.md"
BEGIN, END = "<!-- reproduction:begin -->", "<!-- reproduction:end -->"
#: The dilution-order comparison: the default convention's study and the paper's order.
ORDERS = (("dilution-order", "z of the pruned network (default)"),
          ("triangular", "z of the diluted lattice, then pruned (prune_after)"))
#: The study of gamma_c against z (paper Fig. A3).
CONNECTIVITY = "connectivity"


def summaries(results: Path) -> dict[str, dict]:
    """summary.json of every study folder under ``results``, by folder name."""
    return {p.parent.name: json.loads(p.read_text())
            for p in sorted(results.glob("*/summary.json"))}


def _diff(r: dict) -> str:
    d = r["difference"]
    return "—" if d is None or not math.isfinite(d) else f"{d:+.1f}"


def values_table(found: dict[str, dict]) -> str:
    """Every value fitted here that has a published counterpart, study by study."""
    lines = ["| study | quantity | ours | paper | difference (σ) | paper source |",
             "|---|---|---|---|---|---|"]
    for name, s in found.items():
        for r in s["comparison"]:
            if r["paper"] is None or r["value"] is None:
                continue
            lines.append(f"| {name} | {r['quantity']} | {pm(r['value'], r['error'])} | "
                         f"{pm(r['paper'], r['paper_error'])} | {_diff(r)} | {r['source']} |")
    return "\n".join(lines)


def _system(s: dict) -> str:
    sys_ = s["system"]
    return f"{sys_['model']} d = {sys_['dim']} z = {sys_['z']}"


def provenance_table(found: dict[str, dict]) -> str:
    """Per study: the system, sizes and seeds, samples, CPU hours, code digests."""
    lines = ["| study | system | W (seeds) | samples | CPU hours | code |",
             "|---|---|---|---|---|---|"]
    for name, s in found.items():
        p = s.get("provenance", {})
        sizes = ", ".join(f"{W} ({n})" for W, n in s["n_seeds_by_W"].items())
        hours = p.get("cpu_hours")
        lines.append(f"| {name} | {_system(s)} | {sizes} | "
                     f"{p.get('samples', '—')} | {'—' if hours is None else f'{hours:.3g}'} | "
                     f"{', '.join(p.get('code', [])) or '—'} |")
    return "\n".join(lines)


def critical_by_size(found: dict[str, dict]) -> str:
    """<|gamma_c|>, <K_c> and <psi_c> by W of every study, with standard errors."""
    lines = ["| study | W | curves | <\\|γc\\|> | V(γc) | <K_c> | <ψc> |",
             "|---|---|---|---|---|---|---|"]
    for name, s in found.items():
        for W, n in s["n_curves_by_W"].items():
            cell = {k: pm(s[f"{k}_mean_by_W"].get(W), s[f"{k}_sem_by_W"].get(W))
                    for k in ("gamma_c", "Kc", "psi_c")}
            lines.append(f"| {name} | {W} | {n} | {cell['gamma_c']} | "
                         f"{s['gamma_c_var_by_W'][W]:.3g} | {cell['Kc']} | {cell['psi_c']} |")
    return "\n".join(lines)


def kc_by_model(found: dict[str, dict]) -> str:
    """<K_c/rho> by W and its 1/W -> 0 extrapolation for every study at kappa = 0 (Fig. 7b)."""
    lines = ["| study | system | <K_c/ρ> by W | extrapolated to 1/W → 0 |", "|---|---|---|---|"]
    for name, s in found.items():
        means, sems = s.get("Kc_over_rho_mean_by_W") or {}, s.get("Kc_over_rho_sem_by_W") or {}
        if not means:
            continue
        by_W = ", ".join(f"{W}: {pm(means[W], sems.get(W))}" for W in means)
        lines.append(f"| {name} | {_system(s)} | {by_W} | "
                     f"{pm(s.get('Kc_over_rho_inf'), s.get('Kc_over_rho_inf_err'))} |")
    return "\n".join(lines)


def _order_rows(curves: dict[str, pd.DataFrame], W: int, direction: int | None
                ) -> tuple[list[str], str]:
    """Table rows of both conventions at ``W`` and ``direction`` (None: both pooled, the
    mean over the two directions of each sample) and the Welch t test of their |gamma_c|."""
    rows, picked = [], []
    for label, part in curves.items():
        part = part[part["W"] == W]
        if direction is None:
            part = part.groupby("seed")[["z_network", "abs_gamma_c", "K_c"]].mean()
        else:
            part = part[part["direction"] == direction]
        picked.append(part["abs_gamma_c"])
        rows.append(f"| {label} | {W} | {'both' if direction is None else f'{direction:+d}'} | "
                    f"{len(part)} | {part['z_network'].mean():.3f} | "
                    f"{pm(part['abs_gamma_c'].mean(), part['abs_gamma_c'].sem())} | "
                    f"{pm(part['K_c'].mean(), part['K_c'].sem())} |")
    t = stats.ttest_ind(*picked, equal_var=False)
    which = "the two directions averaged" if direction is None else f"direction {direction:+d}"
    return rows, f"W = {W}, {which}: Welch t = {t.statistic:.2f}, p = {t.pvalue:.2g}"


def dilution_order(results: Path) -> str:
    """|gamma_c|, z and K_c per direction and averaged over both for the two dilution orders,
    on the sizes and seeds both studies hold; the Welch t test of the |gamma_c| means."""
    curves = {}
    for study, label in ORDERS:
        path = results / study / "table.parquet"
        if not path.exists():
            return "(a dilution-order table is missing)"
        curves[label] = samples(load_table(path))
    common = pd.merge(*[c[["W", "seed"]].drop_duplicates() for c in curves.values()])
    curves = {label: c.merge(common) for label, c in curves.items()}
    lines = ["| convention | W | direction | samples | <z_network> | <\\|γc\\|> | <K_c> |",
             "|---|---|---|---|---|---|---|"]
    tests = []
    for W in sorted(common["W"].unique()):
        for direction in (1, -1, None):
            rows, test = _order_rows(curves, int(W), direction)
            lines += rows
            tests.append(test)
    return "\n".join(lines) + "\n\n" + "; ".join(tests) + "."


def _per_network(table: pd.DataFrame) -> pd.DataFrame:
    """|gamma_c| and z_network per network (W, target z, seed), the directions averaged."""
    return samples(table).groupby(["W", "z", "seed"])[["z_network", "abs_gamma_c"]].mean()


def connectivity(results: Path) -> str:
    """<|gamma_c|> by target z, the slope d|gamma_c|/dz_network of a least-squares line through
    the networks (directions averaged), and the shift of gamma_c it predicts for the
    dilution order's shift of z (beside the measured one)."""
    path = results / CONNECTIVITY / "table.parquet"
    if not path.exists():
        return "(the connectivity table is missing)"
    per = _per_network(load_table(path)).reset_index()
    lines = ["| W | target z | networks | <z_network> | <\\|γc\\|> |", "|---|---|---|---|---|"]
    for (W, z), part in per.groupby(["W", "z"]):
        lines.append(f"| {W} | {z:g} | {len(part)} | {part['z_network'].mean():.3f} | "
                     f"{pm(part['abs_gamma_c'].mean(), part['abs_gamma_c'].sem())} |")
    fit = stats.linregress(per["z_network"], per["abs_gamma_c"])
    text = (f"Least squares over the {len(per)} networks: d<|γc|>/dz = "
            f"{pm(fit.slope, fit.stderr)}, |γc| = 0 at z = "
            f"{-fit.intercept / fit.slope:.2f}.")
    orders = [results / study / "table.parquet" for study, _ in ORDERS]
    if all(p.exists() for p in orders):
        a, b = (_per_network(load_table(p)) for p in orders)
        common = a.index.droplevel("z").intersection(b.index.droplevel("z"))
        a, b = (x.droplevel("z").loc[common] for x in (a, b))
        dz = float(b["z_network"].mean() - a["z_network"].mean())
        shift = b["abs_gamma_c"] - a["abs_gamma_c"]
        text += (f" The dilution order moves z_network by {dz:+.3f} (table above), which this "
                 f"slope turns into a shift of |γc| of {pm(fit.slope * dz, fit.stderr * abs(dz))}"
                 f"; measured on the same networks: {pm(shift.mean(), shift.sem())}.")
    return "\n".join(lines) + "\n\n" + text


def block(results: Path) -> str:
    """The generated part of docs/reproduction.md."""
    found = summaries(results)
    return "\n\n".join([BEGIN, "### What was run", provenance_table(found),
                        "### The critical point by size", critical_by_size(found),
                        "### Fitted and published values", values_table(found),
                        "### K_c/ρ by model (Fig. 7b)", kc_by_model(found),
                        "### Dilution order", dilution_order(results),
                        "### γc against z", connectivity(results), END])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=ROOT / "results")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 if the page differs")
    mode.add_argument("--write", action="store_true", help="replace the page's block")
    args = ap.parse_args()
    new = block(args.results)
    if not (args.check or args.write):
        print(new)
        return
    page = PAGE.read_text()
    head, rest = page.split(BEGIN, 1)
    old = BEGIN + rest.split(END, 1)[0] + END
    if args.check:
        sys.exit(0 if old == new else 1)
    PAGE.write_text(head + new + rest.split(END, 1)[1])


if __name__ == "__main__":
    main()
