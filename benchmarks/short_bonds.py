"""Very short bonds (Mikado crossings close together): does the minimization still converge?

    python benchmarks/short_bonds.py [--W 20 50] [--seed 0] [--gamma-max 0.6] [--dgamma 0.05]

Mikado, crosslink z = 3.3, rho = 7. For each W and ``min_segment`` (none, 0.01, 0.05) it
generates the network, reports its smallest and mean rest length, and shears it step-wise
to ``gamma_max`` with the default LAMMPS minimizer (FIRE, ftol 1e-12 on the force 2-norm,
start timestep 0.05 sqrt(l0_min / mu)): steps converged, FIRE iterations, final force
2-norm of the worst step, sigma_xy at the end and the wall time. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import sys
import time

from lmpfiber.models import mikado
from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.protocol.quasistatic import strain_grid, sweep


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, nargs="+", default=[20, 50])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--gamma-max", type=float, default=0.6)
    ap.add_argument("--dgamma", type=float, default=0.05)
    args = ap.parse_args(argv)
    print(f"Mikado rho = 7, crosslink z = 3.3, seed {args.seed}; default Minimizer; "
          f"steps of {args.dgamma} to gamma = {args.gamma_max}\n")
    print("| W | min_segment | nodes | min l0 | mean l0 | steps converged | iterations | "
          "worst fnorm | sigma_xy at end | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|", flush=True)
    for W in args.W:
        for seg in (None, 0.01, 0.05):
            net = mikado(W=W, seed=args.seed, z=3.3, min_segment=seg)
            t0 = time.perf_counter()
            with LammpsShear(net) as sim:
                table = sweep(sim, strain_grid(args.gamma_max, args.dgamma))
            print(f"| {W} | {seg or '-'} | {net.n_nodes} | {net.rest_lengths.min():.2e} | "
                  f"{net.rest_lengths.mean():.3f} | {int(table['converged'].sum())} / "
                  f"{len(table)} | {int(table['iterations'].sum())} | "
                  f"{table['fnorm'].max():.1e} | {table['sigma_xy'].iloc[-1]:.4e} | "
                  f"{time.perf_counter() - t0:.1f} |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
