"""The fold side of ``critical_speed.py`` (run and table), and the comparisons it makes.

``fold_critical``: :func:`lmpfiber.protocol.critical_strain` with ``search="fold"`` in a fresh
LAMMPS engine (CPU of the whole call), then, from the bisection run's journal of the same
sample when it exists: the fold from the bisection's final floppy state (the same floppy
state as the bisection's gamma_c), and the fold's tensions against the bond tensions of the
bisection's first sweep point (gamma_c + 1e-6): their correlation, relative difference and
participation ratios psi.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import triangular
from lmpfiber.observables.forces import participation
from lmpfiber.protocol import critical_strain, preset
from lmpfiber.records import read_journal
from lmpfiber.solvers.critical_state import find_fold


def journal_entries(path: Path) -> list[dict]:
    """The entries of a bisection run's journal (its header left out)."""
    return read_journal(path)[1]


def same_state_comparison(net, journal: Path, direction: int, threshold: float) -> dict:
    """The fold from the bisection's final floppy state, and the tension patterns."""
    entries = [e for e in journal_entries(journal) if "row" in e]
    floppy = [e for e in entries if e["row"]["phase"] in ("bracketing", "bisection")
              and not e["rigid"]]
    sweep = [e for e in entries if e["row"]["phase"] == "sweep"]
    last = floppy[-1]["state"]
    c0 = time.process_time()
    fold = find_fold(net, last.positions, last.gamma, direction)
    out = {"lo_gamma_start": last.gamma, "lo_gamma_fold": fold.gamma,
           "lo_gamma_threshold": fold.threshold_strain(threshold, direction),
           "lo_K_fold": fold.modulus, "lo_stable": fold.stable,
           "lo_cpu": time.process_time() - c0}
    if sweep:
        forces = sweep[0]["forces"]
        predicted = fold.tensions * direction * (sweep[0]["row"]["gamma"] - fold.gamma)
        out.update(tension_correlation=float(np.corrcoef(forces, predicted)[0, 1]),
                   tension_rel_diff=float(np.linalg.norm(forces - predicted)
                                          / np.linalg.norm(forces)),
                   psi_protocol=participation(forces), psi_fold=participation(fold.tensions))
    return out


def fold_critical(W: int, z: float, seed: int, direction: int, scratch: Path) -> dict:
    net = triangular(W=W, z=z, seed=seed)
    p = preset("paper")
    protocol = dataclasses.replace(p.protocol, search="fold")
    c0 = time.process_time()
    with LammpsShear(net, minimizer=p.minimizer) as engine:
        result = critical_strain(engine, protocol, direction=direction)
    cpu = time.process_time() - c0
    found = {"cpu": cpu, "gamma_c": result.gamma_c, "K_c": result.K_c,
             "iterations": result.iterations, "cpu_phases": result.cpu_seconds,
             **{f"fold_{k}": v for k, v in result.fold.items()}}
    journal = scratch / f"W{W}_z{z:g}_seed{seed}_d{direction:+d}_bisection.journal"
    if journal.exists():
        found.update(same_state_comparison(net, journal, direction, protocol.threshold))
    return found


def _exponent(n: list[float], cpu: list[float]) -> float:
    """Least-squares slope of log CPU on log N."""
    return float(np.polyfit(np.log(n), np.log(cpu), 1)[0]) if len(n) > 1 else float("nan")


def _pairs(by: dict, W: int) -> tuple[list[int], list[tuple[dict, dict]]]:
    """The seeds of size W where both methods ran both directions, and their run pairs."""
    seeds = sorted({s for (w, s, d, m) in by if w == W and all(
        (W, s, d2, m2) in by for d2 in (1, -1) for m2 in ("bisection", "fold"))})
    return seeds, [(by[W, s, d, "bisection"], by[W, s, d, "fold"]) for s in seeds
                   for d in (1, -1)]


def _cost_row(W: int, n: int, seeds: list[int], pairs: list, exps: dict) -> str:
    """CPU per sample of both methods and their ratio."""
    failed = sum("fold_error" in f for _, f in pairs)
    pairs = [(b, f) for b, f in pairs if "fold_error" not in f]
    cpu = {m: 2 * float(np.mean([p[i]["cpu"] for p in pairs]))
           for i, m in enumerate(("bisection", "fold"))}
    for m in cpu:
        exps[m][0].append(n)
        exps[m][1].append(cpu[m])
    stable = f"{sum(bool(f['fold_stable']) for _, f in pairs)}" + (
        f" ({failed} not converged: bisection)" if failed else "")
    load = np.mean([r["load_start"][0] for p in pairs for r in p])
    return (f"| {W} | {n} | {','.join(map(str, seeds))} | {cpu['bisection']:.1f} | "
            f"{cpu['fold']:.1f} | {cpu['bisection'] / cpu['fold']:.1f} | "
            f"{stable}/{len(pairs) + failed} | {load:.1f} |")


def _agreement_row(W: int, pairs: list) -> str:
    """The fold against the bisection: from the bisection's final floppy state (``lo``), and
    from the bracketing state where it ends on the bisection's branch (gamma*, K_c, tensions)."""
    pairs = [(b, f) for b, f in pairs if "fold_error" not in f]
    lo = max(abs(f["lo_gamma_threshold"] - b["gamma_c"]) for b, f in pairs)
    raw = max(abs(f["lo_gamma_fold"] - b["gamma_c"]) for b, f in pairs)
    same = [(b, f) for b, f in pairs if abs(f["fold_gamma_fold"] - f["lo_gamma_fold"]) < 1e-9]
    other = [f"seed {b['seed']} {b['direction']:+d}: "
             f"{f['fold_gamma_threshold'] - b['gamma_c']:+.1e}" for b, f in pairs
             if (b, f) not in same]
    thr = max(abs(f["fold_gamma_threshold"] - b["gamma_c"]) for b, f in same)
    k_fold = max(abs(f["fold_K_fold"] / b["K_c"] - 1) for b, f in same)
    k_sweep = max(abs(f["K_c"] / b["K_c"] - 1) for b, f in same)
    corr = min(f["tension_correlation"] for _, f in same)
    psi = max(abs(f["psi_fold"] - f["psi_protocol"]) for _, f in same)
    return (f"| {W} | {len(pairs)} | {lo:.2e} | {raw:.2e} | {len(same)}/{len(pairs)} | "
            f"{thr:.2e} | {k_fold:.1e} | {k_sweep:.1e} | {corr:.7f} | {psi:.4f} | "
            f"{', '.join(other) or '-'} |")


def _phase_row(W: int, n: int, pairs: list, exps: dict) -> str:
    """Mean CPU per direction of each phase, and the fold search's continuation steps."""
    pairs = [(b, f) for b, f in pairs if "fold_error" not in f]
    mean = {(i, k): float(np.mean([p[i]["cpu_phases"].get(k, 0.0) for p in pairs]))
            for i in (0, 1) for k in ("bracketing", "bisection", "fold", "sweep")}
    for key, i, phase in (("bisection search", 0, "bisection"), ("fold search", 1, "fold")):
        exps[key][0].append(n)
        exps[key][1].append(mean[i, phase])
    steps = [f["fold_steps"] for _, f in pairs]
    per_step = sum(f["fold_cpu_seconds"] for _, f in pairs) / sum(steps)
    factorizations = sum(f["fold_factorizations"] for _, f in pairs) / sum(steps)
    return (f"| {W} | {len(pairs)} | {mean[0, 'bracketing']:.1f} | {mean[0, 'bisection']:.1f} "
            f"| {mean[0, 'sweep']:.1f} | {mean[1, 'bracketing']:.1f} | {mean[1, 'fold']:.1f} | "
            f"{mean[1, 'sweep']:.1f} | {np.mean(steps):.0f} ({min(steps)} .. {max(steps)}) | "
            f"{1e3 * per_step:.1f} | {factorizations:.1f} |")


HEADER = ["# CPU of gamma_c: bisection against the fold search", "",
          "`python benchmarks/critical_speed.py table` (runs: `critical_speed.py run --method "
          "bisection|fold`); triangular z = 3.3; CPU = process time of `critical_strain` (one "
          "direction: gamma = 0, bracketing, gamma_c, the two K_c sweep points) on a shared "
          "2-core machine (load averages in the JSON files); per sample = both directions, "
          "over the seeds where both methods ran both directions.", "",
          "| W | N | seeds | bisection CPU/sample (s) | fold CPU/sample (s) | ratio | "
          "stable folds | load (1-min avg, mean) |", "|---|---|---|---|---|---|---|---|"]
AGREEMENT = ["", "The fold against the bisection on the same runs: gamma_thr = gamma* + threshold "
             "/ K_c; (lo) the fold continued from the bisection's final floppy state; the fold "
             "from the bracketing state on the bisection's branch (its fold is the (lo) one "
             "to 1e-9) and there the largest differences of gamma_thr, of K_fold = e*^T K e* / "
             "V and of the sweep's K_c from the bisection's, the smallest correlation of the "
             "tensions Dgamma K e* with the bisection's first sweep state's (gamma_c + 1e-6) "
             "and the largest difference of their psi; the other directions' gamma_thr - "
             "gamma_c (seed and direction):", "",
             "| W | directions | (lo) max abs(gamma_thr - gamma_c) | (lo) max abs(gamma* - "
             "gamma_c) | on the bisection's branch | max abs(gamma_thr - gamma_c) | max rel. "
             "K_fold diff | max rel. K_c diff | min tension corr. | max psi diff | other "
             "branch |", "|---|---|---|---|---|---|---|---|---|---|---|"]


def _solo_rows(by: dict) -> list[str]:
    """Fold runs without a bisection run of the same sample."""
    return [f"| {r['W']} | {r['seed']} | {r['direction']:+d} | {r['cpu']:.1f} | "
            f"{r['fold_cpu_seconds']:.1f} | {r['fold_steps']} | {r['gamma_c']:.10f} | "
            f"{r['K_c']:.5f} | {r['fold_K_fold']:.5f} | {r['fold_stable']} | "
            f"{r['load_start'][0]:.1f} |"
            for (W, s, d, m), r in sorted(by.items())
            if m == "fold" and (W, s, d, "bisection") not in by and "fold_error" not in r]


def write_table(out: Path, target: Path) -> None:
    runs = [json.loads(p.read_text()) for p in sorted(out.glob("*.json"))]
    by = {(r["W"], r["seed"], r["direction"], r["method"]): r for r in runs}
    sizes = [W for W in sorted({r["W"] for r in runs}) if _pairs(by, W)[0]]
    nodes = {W: triangular(W=W, z=3.3, seed=1).n_nodes for W in sizes}
    exps: dict[str, tuple[list, list]] = {k: ([], []) for k in (
        "bisection", "fold", "bisection search", "fold search")}
    lines = HEADER + [_cost_row(W, nodes[W], *_pairs(by, W), exps) for W in sizes]
    lines += AGREEMENT + [_agreement_row(W, _pairs(by, W)[1]) for W in sizes]
    lines += ["", "Per direction, mean CPU (s) of each phase over the same runs (the sweep: the "
              "two K_c points; the fold phase includes the fold search and the engine's "
              "relaxation of the fold state), the fold search's continuation steps, and its CPU "
              "and sparse factorizations per step (all of the fold search over all its steps):", "",
              "| W | directions | bisection: bracketing | bisection | sweep | fold: bracketing "
              "| fold | sweep | continuation steps (min .. max) | fold search CPU per step (ms) "
              "| factorizations per step |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    lines += [_phase_row(W, nodes[W], _pairs(by, W)[1], exps) for W in sizes]
    lines += ["", "Fold runs without a bisection run of the same sample here (CPU of one "
              "direction, its fold search's part, the fold's stability):", "",
              "| W | seed | direction | fold CPU (s) | of it the fold search (s) | continuation "
              "steps | gamma_c | K_c (sweep) | K_fold | stable | load |",
              "|---|---|---|---|---|---|---|---|---|---|---|"] + (
                  _solo_rows(by) or ["| none | | | | | | | | | | |"])
    lines += ["", "Cost exponents (least squares of log CPU on log N over the rows of the "
              "tables: CPU per sample, and the bisection and fold phases per direction, "
              "against N): " + ", ".join(f"{m} x = {_exponent(*exps[m]):.2f}"
                                             for m in exps), ""]
    write_text_atomic(target, "\n".join(lines) + "\n")
    print("\n".join(lines))
