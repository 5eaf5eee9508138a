"""Accuracy against cost of the LAMMPS relaxation settings on a step-wise shear sweep.

For a diluted triangular network (default W = 20, z = 3.3) every strategy shears the same
strain path (uniform steps) and is compared with a tight run (FIRE, ftol 1e-13; the round-off
floor of the force 2-norm is ~2e-14 at W = 20, so FIRE never reaches 1e-14):

* floppy residue: max |sigma_xy| on steps the tight run finds floppy (sigma < 1e-9)
* gamma_R: first grid strain with sigma_xy > 1e-9 (the rigidity test of the protocol)
* sigma error: max relative error of sigma_xy where the tight run has sigma_xy > 1e-8
* cost: wall time, iterations and force evaluations, steps not converged

Usage: python benchmarks/minimizer_accuracy.py [--W 20] [--seed 2] [--dgamma 0.01]
Prints a markdown table (paste it into the README) and writes it to benchmarks/results/.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import triangular
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.protocol.quasistatic import strain_grid, sweep

THRESHOLD = 1e-9

STRATEGIES = [(style, line, ftol) for style, line in (("fire", "quadratic"), ("cg", "quadratic"),
                                                     ("cg", "backtrack"))
              for ftol in (1e-6, 1e-8, 1e-10, 1e-12)]


def run(net, grid, minimizer):
    t0 = time.perf_counter()
    with LammpsShear(net, minimizer=minimizer) as sim:
        table = sweep(sim, grid)
    return table, time.perf_counter() - t0


def first_rigid(table) -> float:
    rigid = table["sigma_xy"].to_numpy() > THRESHOLD
    return float(table["gamma"][rigid].iloc[0]) if rigid.any() else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, default=20)
    ap.add_argument("--z", type=float, default=3.3)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--dgamma", type=float, default=0.01)
    ap.add_argument("--gamma-max", type=float, default=0.6)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" /
                    "minimizer_accuracy.md")
    args = ap.parse_args()
    net = triangular(W=args.W, z=args.z, seed=args.seed)
    grid = strain_grid(args.gamma_max, args.dgamma)
    truth, t_truth = run(net, grid, Minimizer(style="fire", ftol=1e-13))
    s_true = truth["sigma_xy"].to_numpy()
    floppy, rigid = s_true < THRESHOLD, s_true > 1e-8
    lines = [f"Triangular W={args.W}, z={net.z:.4f} (seed {args.seed}), {len(grid)} steps of "
             f"dgamma={args.dgamma}; truth: FIRE ftol 1e-13 ({t_truth:.1f} s), first rigid step "
             f"gamma_R = {first_rigid(truth):.2f}.", "",
             "| minimizer | ftol | wall s | iterations | evaluations | not converged | "
             "floppy residue max abs(sigma_xy) | gamma_R | max rel. error sigma_xy |",
             "|---|---|---|---|---|---|---|---|---|"]
    for style, line, ftol in STRATEGIES:
        m = Minimizer(style=style, line=line, ftol=ftol, polish=None)
        table, wall = run(net, grid, m)
        s = table["sigma_xy"].to_numpy()
        res = np.abs(s[floppy]).max() if floppy.any() else float("nan")
        err = (np.abs(s[rigid] - s_true[rigid]) / s_true[rigid]).max() if rigid.any() else np.nan
        name = style if style == "fire" else f"cg ({line})"
        lines.append(f"| {name} | {ftol:.0e} | {wall:.2f} | {table['iterations'].sum()} | "
                     f"{table['evaluations'].sum()} | {(~table['converged']).sum()} | {res:.1e} | "
                     f"{first_rigid(table):.2f} | {err:.1e} |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    write_text_atomic(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
