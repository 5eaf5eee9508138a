"""Bending rigidity from kappa~ = 1e-7 to 1: convergence, iterations and K/kappa below gamma_c.

Triangular W = 12, z = 3.3 (seed 1, central-force gamma_c ~ 0.2), LAMMPS FIRE at the default
ftol, strain steps of 0.05 to 0.4. Prints a markdown table (paste into the README) and writes
it to benchmarks/results/bending_extremes.md.

Usage: python benchmarks/bending_extremes.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import triangular
from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.protocol.quasistatic import strain_grid, sweep

KAPPAS = (1e-7, 1e-6, 1e-5, 1e-4, 1e-2, 1.0)


def main() -> None:
    net = triangular(W=12, z=3.3, seed=1)
    grid = strain_grid(0.4, 0.05)
    with LammpsShear(net) as sim:
        central = sweep(sim, grid)
    lines = ["| kappa~ | wall s | iterations (max per step) | not converged | any NaN | "
             "K/kappa at gamma=0.1 | K at gamma=0.4 (central force: "
             f"{central['K'].iloc[-1]:.4g}) |", "|---|---|---|---|---|---|---|"]
    for kappa in KAPPAS:
        t0 = time.perf_counter()
        with LammpsShear(net, kappa=kappa) as sim:
            table = sweep(sim, grid)
        wall = time.perf_counter() - t0
        k01 = table.loc[np.isclose(table["gamma"], 0.1), "K"].iloc[0] / kappa
        lines.append(f"| {kappa:.0e} | {wall:.1f} | {table['iterations'].sum()} "
                     f"({table['iterations'].max()}) | {(~table['converged']).sum()} | "
                     f"{bool(table.isna().any().any())} | {k01:.4g} | {table['K'].iloc[-1]:.4g} |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    out = Path(__file__).parent / "results" / "bending_extremes.md"
    write_text_atomic(out, text)
    print(text)


if __name__ == "__main__":
    main()
