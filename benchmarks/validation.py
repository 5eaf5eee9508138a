"""Resumable ensemble of critical strains: triangular z = 3.3, one size, many seeds.

    python benchmarks/validation.py --W 50 --seeds 1 2 3 4 5 6 7 8 9 10 [--workers 2]
        [--settle 0.25 | --settle off]

Each seed runs ``critical_strain`` (positive shear, FIRE + Newton polish, the command line's
protocol defaults) in its own process and is written atomically to
``benchmarks/results/validation/W<W>_seed<seed>.json`` as soon as it finishes; seeds already
stored are skipped, so an interrupted or time-limited run resumes where it stopped. Then it
prints a markdown table of every stored seed of that size and the ensemble mean gamma_c with
its standard error and mean K_c (also K_c / rho, rho = sum l0 / area as in the paper's
Fig. 7b), next to the published gamma_c ~ 0.27 and K_c / rho ~ 0.01.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from lmpfiber.cli.options import settle_value
from lmpfiber.protocol import preset

STORE = Path(__file__).parent / "results" / "validation"


def one(W: int, seed: int, settle: float | None, store: Path) -> dict:
    """gamma_c and K_c of one network (positive shear), its cost and rho. A killed seed
    resumes from its journal in ``store`` (CPU then counts the resumed part only)."""
    from lmpfiber.models import triangular
    from lmpfiber.engines.lammps import LammpsShear, Minimizer
    from lmpfiber.protocol import Protocol, critical_strain

    net = triangular(W=W, z=3.3, seed=seed)
    protocol, minimizer = Protocol(settle=settle), Minimizer(polish="newton")
    c0 = time.process_time()
    with LammpsShear(net, minimizer=minimizer) as sim:
        result = critical_strain(sim, protocol, journal=store / f"W{W}_seed{seed}.journal")
    # cpu_seconds: the process total (the result's per-phase CPU dict would overwrite it)
    found = {k: v for k, v in result.as_dict().items() if k != "cpu_seconds"}
    return {"W": W, "seed": seed, "z": net.z, "rho": net.length_density,
            "settle": settle, "newton_maxiter": minimizer.ladder.max_cap,
            "cpu_seconds": time.process_time() - c0, **found}


def stored(W: int, store: Path = STORE) -> list[dict]:
    """The stored seeds of size W, by seed."""
    found = [json.loads(p.read_text()) for p in store.glob(f"W{W}_seed*.json")]
    return sorted(found, key=lambda r: r["seed"])


def table(W: int, store: Path = STORE) -> str:
    rows = stored(W, store)
    lines = ["| seed | settle | Newton cap | gamma_c | bracket width | K_c | K_c / rho "
             "| floppy max abs(sigma) | iterations | CPU (min) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['seed']} | {r['settle']} | {r['newton_maxiter']} | "
                     f"{r['gamma_c']:.9f} | {r['width']:.1e} | "
                     f"{r['K_c']:.5f} | {r['K_c'] / r['rho']:.5f} | {r['floppy_sigma_max']:.1e} | "
                     f"{r['iterations']} | "
                     f"{r['cpu_seconds'] / 60:.1f} |")
    if len(rows) >= 2:
        gc = np.array([r["gamma_c"] for r in rows])
        kc = np.array([r["K_c"] for r in rows])
        kr = kc / np.array([r["rho"] for r in rows])
        sem = lambda a: a.std(ddof=1) / np.sqrt(len(a))  # noqa: E731
        lines.append(f"\nW = {W}, {len(rows)} seeds: mean gamma_c = {gc.mean():.4f} +- "
                     f"{sem(gc):.4f} (standard error; published ~0.27), mean K_c = "
                     f"{kc.mean():.4f} +- {sem(kc):.4f}, mean K_c / rho = {kr.mean():.4f} +- "
                     f"{sem(kr):.4f} (published ~0.01)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    from lmpfiber.io.atomic import write_text_atomic

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, default=50)
    ap.add_argument("--seeds", type=int, nargs="*", default=list(range(1, 11)))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--settle", type=settle_value, default=preset("paper").protocol.settle)
    ap.add_argument("--store", type=Path, default=STORE,
                    help=f"folder of the seed records (default {STORE})")
    args = ap.parse_args(argv)
    store = args.store
    store.mkdir(parents=True, exist_ok=True)
    todo = [s for s in args.seeds if not (store / f"W{args.W}_seed{s}.json").exists()]
    if todo:
        with ProcessPoolExecutor(max_workers=args.workers,
                                 mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(one, args.W, s, args.settle, store): s for s in todo}
            for future in as_completed(futures):
                r = future.result()
                write_text_atomic(store / f"W{args.W}_seed{r['seed']}.json",
                                  json.dumps(r, indent=1) + "\n")
                (store / f"W{args.W}_seed{r['seed']}.journal").unlink(missing_ok=True)
                print(f"seed {r['seed']}: gamma_c = {r['gamma_c']:.9f}, K_c = {r['K_c']:.5f}, "
                      f"{r['cpu_seconds'] / 60:.1f} min CPU", flush=True)
    print(table(args.W, store))


if __name__ == "__main__":
    main()
