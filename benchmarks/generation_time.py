"""Wall time of the network generators at several system sizes (undiluted, one seed each).

Per model and W: generation time, nodes, bonds, connectivity z (2 Nb / N over bonded nodes),
and the smallest and mean rest length. For packings also the packing fraction at jamming.
2D models at W = 20, 50, 100; the 3D packing at W = 6, 10, 20 (N = W^3 particles).

Usage: python benchmarks/generation_time.py [--seed 0] [--quick]
(--quick: W = 20 and 3D W = 6 only). Prints a markdown table and writes it to
benchmarks/results/generation_time.md.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.models import mikado, triangular, voronoi
from lmpfiber.models.packing import jam

CASES = [("triangular", 2, (20, 50, 100)), ("mikado", 2, (20, 50, 100)),
         ("voronoi", 2, (20, 50, 100)), ("packing", 2, (20, 50, 100)), ("packing", 3, (6, 10, 20))]


def build(model: str, dim: int, W: int, seed: int):
    """The network and the packing fraction at jamming (NaN for non-packings)."""
    if model == "packing":
        return jam(W=W, seed=seed, dim=dim)
    factory = {"triangular": lambda: triangular(W=W, seed=seed, cut=False),
               "mikado": lambda: mikado(W=W, seed=seed),
               "voronoi": lambda: voronoi(W=W, seed=seed)}[model]
    return float("nan"), factory()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="smallest size of each model only")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" /
                    "generation_time.md")
    args = ap.parse_args()
    lines = [f"Generation time, seed {args.seed}, one core ({platform.processor() or 'cpu'}); "
             "undiluted networks (triangular uncut), Mikado at rho = 7.", "",
             "| model | dim | W | seconds | nodes | bonds | z | min l0 | mean l0 | phi_J |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    for model, dim, sizes in CASES:
        for W in sizes[:1] if args.quick else sizes:
            start = time.perf_counter()
            phi, net = build(model, dim, W, args.seed)
            wall = time.perf_counter() - start
            lines.append(f"| {model} | {dim} | {W} | {wall:.2f} | {net.n_nodes} | {net.n_bonds} "
                         f"| {net.z:.4f} | {net.rest_lengths.min():.2e} | "
                         f"{net.rest_lengths.mean():.3f} | {phi:.5f} |")
            print(lines[-1], flush=True)
    write_text_atomic(args.out, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
