"""gamma_c and K_c on three floppy branches of the same networks, and the fold against the bisection.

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
``table`` gives per size the mean and spread of gamma_c and K_c on each branch, the branch
differences, and the two-sample KS test (scipy.stats.ks_2samp) of the fold against the
bisection on the FIRE branch.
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


BRANCHES = ("fire_fold", "lbfgs_fold", "minimum_norm_fold")


def _row(W: int, rs: list[dict]) -> str:
    """Per size: means, branch differences against the bisection, KS of the FIRE fold."""
    gb = np.array([r["fire_bisection"]["gamma_c"] for r in rs])
    Kb = np.array([r["fire_bisection"]["K_c"] for r in rs])
    cells = [f"{W}", f"{len(rs)}", f"{gb.mean():.5f} ({gb.std(ddof=1):.5f})", f"{Kb.mean():.4f}"]
    for k in BRANCHES:
        failed = sum(k in r and "error" in r[k] for r in rs)
        have = [r for r in rs if k in r and "error" not in r[k]]
        if len(have) < 2:
            cells.append("-")
            continue
        g = np.array([r[k]["gamma_threshold"] - r["fire_bisection"]["gamma_c"] for r in have])
        K = np.array([r[k]["K_fold"] for r in have])
        unstable = sum(not r[k]["stable"] for r in have)
        cells.append(f"{len(have)}: {g.mean():+.1e} ({g.std(ddof=1):.1e}), "
                     f"{int((abs(g) > 1e-6).sum())} off > 1e-6, <K_c> {K.mean():.4f}"
                     + (f", {unstable} unstable" if unstable else "")
                     + (f", {failed} not converged" if failed else ""))
    ok = [r for r in rs if "error" not in r["fire_fold"]]
    g = np.array([r["fire_fold"]["gamma_threshold"] for r in ok])
    K = np.array([r["fire_fold"]["K_fold"] for r in ok])
    p = (stats.ks_2samp(g, gb).pvalue, stats.ks_2samp(K, Kb).pvalue)
    se = [abs(np.mean(a) - np.mean(b)) / np.sqrt(np.var(b, ddof=1) / len(b))
          for a, b in ((g, gb), (K, Kb))]
    cells += [f"{p[0]:.3f}, {p[1]:.3f}", f"{se[0]:.2f}, {se[1]:.2f}"]
    return "| " + " | ".join(cells) + " |"


def table(_: argparse.Namespace) -> None:
    runs = [json.loads(p.read_text()) for p in sorted(OUT.glob("*.json"))]
    runs = [r for r in runs if "fire_fold" in r]
    lines = ["# gamma_c and K_c on three branches (positive shear, triangular z = 3.3)", "",
             "`python benchmarks/branch_dependence.py table`. Each fold's gamma_thr = gamma* + "
             "threshold / K_c (what the bisection measures on the same branch) minus the "
             "bisection's gamma_c of the same network: mean (std) over the networks where the "
             "branch was computed, and how many differ by more than 1e-6; <K_c> of the folds "
             "is e*^T K e* / V. KS: scipy.stats.ks_2samp of the FIRE fold's gamma_thr and K_c "
             "against the bisection's gamma_c and K_c; mean diff / SE: the difference of the "
             "means over the bisection's standard error.", "",
             "| W | networks | <gamma_c> bisection (std) | <K_c> bisection | FIRE fold | L-BFGS "
             "fold | min-norm fold from gamma = 0 | KS p (gamma_c, K_c) | mean diff / SE "
             "(gamma_c, K_c) |", "|---|---|---|---|---|---|---|---|---|"]
    lines += [_row(W, [r for r in runs if r["W"] == W]) for W in sorted({r["W"] for r in runs})]
    lines += ["", "Per network (gamma_thr of each fold; the bisection's gamma_c):", "",
              "| W | seed | bisection | FIRE fold | L-BFGS fold | min-norm fold |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {r['W']} | {r['seed']} | {r['fire_bisection']['gamma_c']:.8f} | "
              + " | ".join(f"{r[k]['gamma_threshold']:.8f}" if "gamma_threshold" in r.get(k, {})
                           else ("not converged" if k in r else "-") for k in BRANCHES)
              + " |" for r in sorted(runs, key=lambda r: (r["W"], r["seed"]))]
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
