"""gamma_c and K_c on three floppy branches of the same networks, the folds against the bisection.

    python benchmarks/branch_dependence.py run --W 20 36 50 --seeds $(seq 1 20)
    python benchmarks/branch_dependence.py table   # writes benchmarks/results/branch_dependence.md

Positive shear, triangular z = 3.3, paper preset. Per network:

* **FIRE branch** (today's protocol): the bisection's gamma_c and K_c, read from the
  ``critical_speed.py run --method bisection`` JSON of the same sample, and the fold from
  that run's last floppy bracketing state (read from its journal in ``--scratch``);
* **L-BFGS branch**: the protocol's bracketing with the scipy reference engine (L-BFGS-B,
  then its damped Newton; settled rigidity as in the paper preset), then the fold from its
  last floppy state;
* **minimum-norm branch**: the fold continued from the undeformed network at gamma = 0, no
  minimizer at all (the quasi-static limit of overdamped motion).

Each fold gives gamma* and K_c = e*^T K e* / V (:mod:`lmpfiber.solvers.critical_state`);
gamma_threshold = gamma* + threshold / K_c is what the bisection measures on the same branch.
``table`` gives per size and branch the differences of gamma_thr from the bisection's gamma_c
(mean, spread, how many networks differ), <K_c>, the two-sample KS tests
(scipy.stats.ks_2samp) and the mean differences in standard errors of gamma_c and K_c
against the bisection's, and the continuation's cost. A fold that does not converge is kept
as ``{"error": ...}`` and counted.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy import stats

from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import ConvergenceError
from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import triangular
from lmpfiber.protocol import preset
from lmpfiber.protocol.runner import Runner
from lmpfiber.protocol.search import bracket
from lmpfiber.solvers.critical_state import find_fold

HERE = Path(__file__).parent
OUT = HERE / "results" / "branch_dependence"
SPEED = HERE / "results" / "critical_speed"
SCRATCH = Path("/tmp/lmpfiber-critical-speed")
THRESHOLD = preset("paper").protocol.threshold


def fold_entry(net, positions, gamma: float) -> dict:
    """The fold from (positions, gamma), or {"error": ...} where it does not converge."""
    c0 = time.process_time()
    try:
        fold = find_fold(net, positions, gamma, 1)
    except ConvergenceError as err:
        return {"gamma_start": gamma, "error": str(err), "cpu": time.process_time() - c0}
    return {"gamma_start": gamma, "gamma_fold": fold.gamma,
            "gamma_threshold": fold.threshold_strain(THRESHOLD, 1), "K_fold": fold.modulus,
            "stable": fold.stable, "residual": fold.residual, "steps": fold.steps,
            "cpu": time.process_time() - c0}


def lbfgs_start(net) -> tuple[np.ndarray, float, float]:
    """The reference engine's last floppy bracketing state (positions, gamma) and CPU."""
    c0 = time.process_time()
    engine = ReferenceShear(net)
    runner = Runner(engine, preset("paper").protocol, None)
    runner.relaxed(None, "initial", 0)
    b = bracket(runner, 1)
    engine.restore_state(b.floppy)
    return engine.positions(), b.lo, time.process_time() - c0


def fire_entries(W: int, seed: int, scratch: Path) -> dict:
    from fold_benchmark import journal_entries  # kept beside this script
    bis = json.loads((SPEED / f"W{W}_z3.3_seed{seed}_d+1_bisection.json").read_text())
    entries = [e for e in journal_entries(scratch / Path(bis["journal"]).name) if "row" in e]
    floppy = [e for e in entries if e["row"]["phase"] == "bracketing" and not e["rigid"]][-1]
    return {"bisection": {"gamma_c": bis["gamma_c"], "K_c": bis["K_c"], "cpu": bis["cpu"]},
            "state": floppy["state"]}


def run(args: argparse.Namespace) -> None:
    """One JSON per network; a rerun adds the branches it lacks."""
    OUT.mkdir(parents=True, exist_ok=True)
    for W in args.W:
        for seed in args.seeds:
            path = OUT / f"W{W}_seed{seed}.json"
            if not (SPEED / f"W{W}_z3.3_seed{seed}_d+1_bisection.json").exists():
                continue
            record = json.loads(path.read_text()) if path.exists() else {"W": W, "seed": seed}
            net = triangular(W=W, z=3.3, seed=seed)
            if "fire_fold" not in record and "fire" in args.branches:
                fire = fire_entries(W, seed, args.scratch)
                record["fire_bisection"] = fire["bisection"]
                record["fire_fold"] = fold_entry(net, fire["state"].positions,
                                                 fire["state"].gamma)
            if "minimum_norm_fold" not in record and "minimum-norm" in args.branches:
                record["minimum_norm_fold"] = fold_entry(net, net.positions, 0.0)
            if "lbfgs_fold" not in record and "lbfgs" in args.branches:
                x, gamma, cpu = lbfgs_start(net)
                record["lbfgs_fold"] = {**fold_entry(net, x, gamma), "bracketing_cpu": cpu}
            write_text_atomic(path, json.dumps(record, indent=1, default=float))
            print(W, seed, {k: v.get("gamma_threshold", v.get("gamma_c"))
                            for k, v in record.items() if isinstance(v, dict)}, flush=True)


BRANCHES = {"fire_fold": "fold from FIRE's bracketing state",
            "lbfgs_fold": "fold from L-BFGS's bracketing state",
            "minimum_norm_fold": "minimum-norm fold from gamma = 0"}


def _reference_row(W: int, rs: list[dict]) -> str:
    """The bisection (FIRE, today's protocol) over the networks of one size."""
    g = np.array([r["fire_bisection"]["gamma_c"] for r in rs])
    K = np.array([r["fire_bisection"]["K_c"] for r in rs])
    return (f"| {W} | bisection (FIRE, the reference) | {len(rs)} | <gamma_c> {g.mean():.5f} "
            f"(std {g.std(ddof=1):.5f}, SE {g.std(ddof=1) / np.sqrt(len(g)):.5f}) | - | "
            f"{K.mean():.4f} (std {K.std(ddof=1):.4f}) | - | - | - | - |")


def _branch_row(W: int, rs: list[dict], key: str) -> str | None:
    """One branch against the bisection on the networks where its fold converged: the
    differences of gamma_thr, <K_c>, two-sample KS p-values and |mean difference| / SE (the
    bisection's standard error over the same networks)."""
    failed = sum(key in r and "error" in r[key] for r in rs)
    have = [r for r in rs if key in r and "error" not in r[key]]
    if len(have) < 2:
        return None
    gb = np.array([r["fire_bisection"]["gamma_c"] for r in have])
    Kb = np.array([r["fire_bisection"]["K_c"] for r in have])
    g = np.array([r[key]["gamma_threshold"] for r in have])
    K = np.array([r[key]["K_fold"] for r in have])
    d = g - gb
    p = [stats.ks_2samp(a, b).pvalue for a, b in ((g, gb), (K, Kb))]
    se = [abs(a.mean() - b.mean()) / (b.std(ddof=1) / np.sqrt(len(b))) for a, b in
          ((g, gb), (K, Kb))]
    unstable = sum(not r[key]["stable"] for r in have)
    steps = [r[key]["steps"] for r in have]
    cpu = [r[key]["cpu"] for r in rs if key in r]
    count = f"{len(have)}" + (f" (+{failed} not converged)" if failed else "") + (
        f", {unstable} unstable" if unstable else "")
    return (f"| {W} | {BRANCHES[key]} | {count} | {d.mean():+.1e} (std {d.std(ddof=1):.1e}, "
            f"min {d.min():+.1e}, max {d.max():+.1e}) | {int((abs(d) > 1e-6).sum())} | "
            f"{K.mean():.4f} against {Kb.mean():.4f} ({K.mean() / Kb.mean() - 1:+.1%}) | "
            f"{p[0]:.3f}, {p[1]:.3f} | {se[0]:.2f}, {se[1]:.2f} | "
            f"{np.median(steps):.0f} ({max(steps)}) | {np.median(cpu):.1f} ({max(cpu):.1f}) |")


def _network_row(r: dict) -> str:
    cells = [f"{r[k]['gamma_threshold']:.8f}" if "gamma_threshold" in r.get(k, {})
             else ("not converged" if k in r else "-") for k in BRANCHES]
    return (f"| {r['W']} | {r['seed']} | {r['fire_bisection']['gamma_c']:.8f} | "
            + " | ".join(cells) + " |")


def table(_: argparse.Namespace) -> None:
    runs = [json.loads(p.read_text()) for p in sorted(OUT.glob("*.json"))]
    runs = [r for r in runs if "fire_bisection" in r]
    lines = ["# gamma_c and K_c on three branches (positive shear, triangular z = 3.3)", "",
             "`python benchmarks/branch_dependence.py table` (runs: `branch_dependence.py "
             "run`). Per branch, over the networks where its fold converged: gamma_thr = "
             "gamma* + threshold / K_c (what the bisection measures on the same branch) minus "
             "the bisection's gamma_c of the same network, and on how many networks the two "
             "differ by more than 1e-6; <K_c> of the folds (e*^T K e* / V) against the "
             "bisection's (its sweep) on the same networks; KS: scipy.stats.ks_2samp p-values "
             "of the branch's gamma_thr and K_c against the bisection's; |mean difference| / "
             "SE: over the bisection's standard error on the same networks; the fold's "
             "continuation steps and CPU (process time; the machine shared).", "",
             "| W | branch | networks | gamma_thr - gamma_c(bisection): mean (std, min, max) "
             "| off by > 1e-6 | <K_c> | KS p (gamma_c, K_c) | mean diff / SE (gamma_c, K_c) | "
             "continuation steps: median (max) | fold CPU (s, failed ones too): median (max) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for W in sorted({r["W"] for r in runs}):
        rs = [r for r in runs if r["W"] == W]
        lines.append(_reference_row(W, rs))
        lines += [row for key in BRANCHES if (row := _branch_row(W, rs, key)) is not None]
    lines += ["", "Per network (gamma_thr of each fold; the bisection's gamma_c):", "",
              "| W | seed | bisection | " + " | ".join(BRANCHES.values()) + " |",
              "|---|---|---|---|---|---|"]
    lines += [_network_row(r) for r in sorted(runs, key=lambda r: (r["W"], r["seed"]))]
    write_text_atomic(HERE / "results" / "branch_dependence.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--W", type=int, nargs="+", default=[20, 36, 50])
    r.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 21)))
    r.add_argument("--scratch", type=Path, default=SCRATCH)
    r.add_argument("--branches", nargs="+", choices=("fire", "minimum-norm", "lbfgs"),
                   default=["fire", "minimum-norm", "lbfgs"])
    sub.add_parser("table")
    args = ap.parse_args(argv)
    (run if args.command == "run" else table)(args)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.exit(main())
