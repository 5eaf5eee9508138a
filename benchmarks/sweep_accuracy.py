"""Error of sigma(Dgamma) and K(Dgamma) above gamma_c against run time, by relaxation strategy,
and what the strain steps change (sweep points per decade, bracketing step dgamma).

    python benchmarks/sweep_accuracy.py [--W 20] [--seed 1] [--reference fire:1e-13]
        [--strategies fire:1e-10 fire:1e-12 cg-quadratic:1e-12 newton:1e-12 settle:1e-12]
        [--per-decade 4 16 32] [--dgamma 0.005 0.02]

Every run is :func:`lmpfiber.protocol.run_sample` in the + direction on one triangular network
(z = 3.3): bracketing by dgamma, 20 bisections, the sweep to Dgamma = gamma - gamma_c = 1e-1.
Table 1 compares each strategy (``accuracy_vs_cost.FAMILIES``) with the reference run at the
same protocol: relative errors of gamma_c, K_c and of sigma_xy and K at Dgamma = 1e-4, 1e-3,
1e-2 and 1e-1 (sweep points of every grid: log-spaced from 1e-6 with a whole number of points
per decade; K = d sigma / d gamma of the sweep, :func:`lmpfiber.physics.shear.differential_modulus`,
one-sided at the sweep's end, Dgamma = 1e-1),
CPU (process) time and iterations. Table 2 keeps the default strategy (``settle:1e-12``, the
command-line defaults) and changes the strain steps: per_decade against the finest grid run
(K's finite-difference error; sigma at the same strains is unchanged unless the path is), and
dgamma against dgamma = 0.01 (a different bracketing path reaches other floppy states, so this
is the protocol's own history dependence, not a minimizer error). Results are cached in
benchmarks/results/sweep_accuracy.json (an interrupted run resumes; delete entries to redo
them: the table lists the code digests of its rows); writes benchmarks/results/sweep_accuracy.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
from accuracy_vs_cost import FAMILIES, minimizer

from lmpfiber.errors import ConvergenceError
from lmpfiber.models import triangular
from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.protocol import Protocol, run_sample
from lmpfiber.provenance import code_digest

RESULTS = Path(__file__).parent / "results"
#: Excess strains at which sigma and K are compared (points of every sweep grid used).
EXCESS = (1e-4, 1e-3, 1e-2, 1e-1)
DEFAULT_STRATEGY = "settle:1e-12"


def run(net, name: str, protocol: Protocol) -> dict:
    """One + direction of ``run_sample``: gamma_c, K_c, the converged sweep rows (excess,
    sigma_xy, K), cost; ``failed`` holds the error of a run that did not finish."""
    protocol = dataclasses.replace(protocol, **FAMILIES[name.split(":")[0]][1])
    c0 = time.process_time()
    try:
        with LammpsShear(net, minimizer=minimizer(name)) as sim:
            sample = run_sample(sim, protocol, directions=(1,))
    except ConvergenceError as err:
        return {"failed": str(err).split(";")[0], "cpu_seconds": time.process_time() - c0}
    t = sample.table
    sweep = t[(t["phase"] == "sweep") & t["converged"]]
    crit = sample.critical[1]
    return {"gamma_c": crit.gamma_c, "K_c": crit.K_c, "sweep_stop": crit.sweep_stop,
            "excess": sweep["excess"].tolist(), "sigma": sweep["sigma_xy"].tolist(),
            "K": sweep["K"].tolist(), "cpu_seconds": time.process_time() - c0,
            "iterations": int(t["iterations"].sum()), "code": code_digest()}


def at_excess(res: dict, key: str) -> dict[float, float]:
    """``key`` (sigma or K) at the points of ``EXCESS`` the run's sweep reached."""
    out, x = {}, np.asarray(res["excess"])
    for target in EXCESS:
        k = int(np.argmin(np.abs(np.log(x / target)))) if len(x) else -1
        if k >= 0 and abs(np.log(x[k] / target)) < 1e-6:
            out[target] = res[key][k]
    return out


def relative_errors(res: dict, ref: dict) -> list[str]:
    """gamma_c, K_c, then sigma and K at each ``EXCESS`` point, relative to ``ref``."""
    cells = [abs(res["gamma_c"] - ref["gamma_c"]) / abs(ref["gamma_c"]),
             abs(res["K_c"] - ref["K_c"]) / abs(ref["K_c"])]
    for key in ("sigma", "K"):
        mine, theirs = at_excess(res, key), at_excess(ref, key)
        cells += [abs(mine[e] - theirs[e]) / abs(theirs[e]) if e in mine and e in theirs
                  else float("nan") for e in EXCESS]
    return [f"{c:.1e}" for c in cells]


def header(first: str) -> list[str]:
    cols = ([first, "γc", "Kc"] + [f"σ at {e:g}" for e in EXCESS] + [f"K at {e:g}" for e in EXCESS]
            + ["CPU s", "iterations"])
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]


def row(label: str, res: dict, ref: dict) -> str:
    for run_, what in ((res, "failed"), (ref, "its reference failed")):
        if "failed" in run_:
            return f"| {label} | {what}: {run_['failed']} |"
    cells = [label] + relative_errors(res, ref) + [f"{res['cpu_seconds']:.1f}",
                                                   str(res["iterations"])]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--reference", default="fire:1e-13")
    ap.add_argument("--strategies", nargs="+", default=["fire:1e-10", "fire:1e-12",
                                                        "cg-quadratic:1e-12", "newton:1e-12",
                                                        DEFAULT_STRATEGY])
    ap.add_argument("--per-decade", type=int, nargs="+", default=[4, 16, 32])
    ap.add_argument("--dgamma", type=float, nargs="+", default=[0.005, 0.02])
    args = ap.parse_args()
    base = Protocol(excess_max=EXCESS[-1], settle=None)
    net = triangular(W=args.W, z=3.3, seed=args.seed)
    path = RESULTS / "sweep_accuracy.json"
    cache = json.loads(path.read_text()) if path.exists() else {}
    runs = cache.setdefault(f"W{args.W}_seed{args.seed}", {})

    def get(name: str, protocol: Protocol, key: str) -> dict:
        if key not in runs:
            runs[key] = run(net, name, protocol)
            write_text_atomic(path, json.dumps(cache, indent=1))
            done = runs[key]
            print(key, done.get("failed") or f"gamma_c {done['gamma_c']:.12g} K_c "
                  f"{done['K_c']:.6g} CPU {done['cpu_seconds']:.1f} s", flush=True)
        return runs[key]

    ref = get(args.reference, base, args.reference)
    if "failed" in ref:
        raise SystemExit(f"reference {args.reference} did not finish: {ref['failed']}")
    lines = [f"Triangular W = {args.W}, z = 3.3, seed {args.seed}, + direction, `run_sample` "
             f"to Dgamma = 1e-1 ({base.per_decade} sweep points per decade, dgamma "
             f"{base.dgamma:g}, {base.bisections} bisections); relative errors against {args.reference} at the "
             "same protocol; CPU = process time on a shared 2-core machine.", ""]
    lines += header("strategy")
    lines += [row(name, get(name, base, name), ref) for name in args.strategies]
    finest = max([base.per_decade] + args.per_decade)
    grids = {k: get(DEFAULT_STRATEGY, dataclasses.replace(base, per_decade=k),
                    f"{DEFAULT_STRATEGY} per_decade {k}")
             for k in args.per_decade if k != base.per_decade}
    grids[base.per_decade] = get(DEFAULT_STRATEGY, base, DEFAULT_STRATEGY)
    steps = {d: get(DEFAULT_STRATEGY, dataclasses.replace(base, dgamma=d),
                    f"{DEFAULT_STRATEGY} dgamma {d:g}") for d in args.dgamma}
    lines += ["", f"Strain steps, {DEFAULT_STRATEGY}: sweep points per decade against the "
              f"finest grid ({finest}), bracketing step dgamma against {base.dgamma:g} "
              "(the protocol's history dependence).", ""]
    lines += header("strain steps")
    lines += [row(f"per_decade {k}", grids[k], grids[finest]) for k in sorted(grids)
              if k != finest]
    lines += [row(f"dgamma {d:g}", steps[d], grids[base.per_decade]) for d in sorted(steps)]
    digests = sorted({r.get("code", "-") for r in runs.values()})
    lines += ["", f"Code digests of the rows (`lmpfiber.provenance.code_digest`): {', '.join(digests)}."]
    text = "\n".join(lines) + "\n"
    write_text_atomic(RESULTS / "sweep_accuracy.md", text)
    print(text)


if __name__ == "__main__":
    main()
