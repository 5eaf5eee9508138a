"""Settled rigidity (``Protocol(settle=...)``) against full convergence of every trial.

    python benchmarks/settled_rigidity.py --W 12 20 --seeds 0 1 2 [--settle 0.25] [--margin 1000]

Triangular z = 3.3, LAMMPS with FIRE + Newton polish (ftol 1e-12, the minimizer of
``lmpfiber critical``), one direction (+). For each network, gamma_c (20 bisections) and K_c with every trial converged
(``settle=None``) and with the settled-rigidity test, and one markdown row each: the relative
difference of gamma_c and K_c, the trials declared rigid early, iterations and CPU time of both.
gamma_c agrees exactly only if every trial is classified the same way and the floppy states,
relaxed along the ladder instead of in one run, stay on the same path.
"""

from __future__ import annotations

import argparse
import time

from lmpfiber.models import triangular
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.protocol import Protocol, critical_strain


def _run(net, protocol):
    rows = []
    c0 = time.process_time()
    with LammpsShear(net, minimizer=Minimizer(polish="newton")) as sim:
        result = critical_strain(sim, protocol, on_step=rows.append)
    return result, rows, time.process_time() - c0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, nargs="+", default=[12, 20])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--settle", type=float, default=0.25)
    ap.add_argument("--margin", type=float, default=1000.0)
    args = ap.parse_args(argv)
    full = Protocol(settle=None)
    fast = Protocol(settle=args.settle, settle_margin=args.margin)
    print(f"settle = {args.settle:g}, settle_margin = {args.margin:g}; triangular z = 3.3, "
          "direction +, FIRE + Newton polish\n")
    print("| W | seed | gamma_c (full) | rel. diff gamma_c | rel. diff K_c | settled trials | "
          "iterations full / settled | CPU s full / settled |")
    print("|---|---|---|---|---|---|---|---|", flush=True)
    for W in args.W:
        for seed in args.seeds:
            net = triangular(W=W, z=3.3, seed=seed)
            a, _, ta = _run(net, full)
            b, rows, tb = _run(net, fast)
            n_settled = sum(r["settled"] for r in rows)
            n_rigid = sum(r["rigid"] for r in rows if r["phase"] in ("bracketing", "bisection"))
            print(f"| {W} | {seed} | {a.gamma_c:.9f} | {abs(b.gamma_c / a.gamma_c - 1):.1e} | "
                  f"{abs(b.K_c / a.K_c - 1):.1e} | {n_settled} of {n_rigid} rigid | "
                  f"{a.iterations} / {b.iterations} | {ta:.1f} / {tb:.1f} |", flush=True)


if __name__ == "__main__":
    main()
