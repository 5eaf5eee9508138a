"""Paper Figs. A1 and A2: snapshots of diluted networks and the bond-length distributions.

Fig. A1: one PNG per model, diluted as in the paper (triangular, packing 2D/3D to z = 3.3,
Voronoi to 2.6; Mikado to 3.0, because at rho = 7 its undiluted z = 2 Nb / N is ~3.13 < 3.3,
see lmpfiber.models.mikado). Fig. A2: rest-length distributions of the undiluted Mikado and
Voronoi networks (W = 50, two seeds each pooled).

Usage: python -m analysis.network_figures [--out analysis/figures]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from lmpfiber.models import mikado, packing, triangular, voronoi
from lmpfiber.analysis.snapshot import bond_length_distribution, snapshot

SNAPSHOTS = {
    "a1a_triangular": lambda: triangular(W=30, z=3.3, seed=1),
    "a1b_mikado": lambda: mikado(W=30, z=3.0, seed=1),
    "a1c_voronoi": lambda: voronoi(W=30, z=2.6, seed=1),
    "a1d_packing2d": lambda: packing(W=30, z=3.3, seed=1),
    "a1e_packing3d": lambda: packing(W=8, z=3.3, seed=1, dim=3),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "figures")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for name, build in SNAPSHOTS.items():
        net = build()
        snapshot(net, args.out / f"{name}.png", title=f"{name[4:]}: {net!r}")
        print(f"{args.out / name}.png: {net}")
    lengths = {"Mikado": [mikado(W=50, seed=s) for s in (0, 1)],
               "Voronoi": [voronoi(W=50, seed=s) for s in (0, 1)]}
    bond_length_distribution(lengths, args.out / "a2_bond_lengths.png")
    print(f"{args.out / 'a2_bond_lengths.png'}")


if __name__ == "__main__":
    main()
