"""Error against run time of every LAMMPS relaxation strategy on the critical-strain protocol.

For diluted triangular networks (z = 3.3, fixed seeds) every strategy runs
:func:`lmpfiber.protocol.critical_strain` (bracketing by dgamma, bisection, the first two sweep
points for K_c) and is compared with a tight reference run of the same network:

* gamma_c error: |gamma_c - gamma_c,ref| / gamma_c,ref
* K_c error: |K_c - K_c,ref| / |K_c,ref| (K at gamma_c+, mu/l0 units)
* sigma error: max relative error of sigma_xy on the bracketing steps (the same strain grid
  k dgamma for every strategy) where the reference has sigma_xy > 1e-8
* cost: wall time (s), force evaluations and iterations (LAMMPS + Newton) of the whole run

Strategies: LAMMPS FIRE, CG (``min_modify line backtrack``) and CG with ``line quadratic``
at ftol 1e-8 ... 1e-12, the accelerated ``newton`` strategy (FIRE to ``newton_ftol``, then
the reference trust-region Newton, ladder of :class:`lmpfiber.engines.lammps.Minimizer`) and
``settle`` (``newton`` with the settled-rigidity protocol, ``Protocol(settle=0.25)``) and
``interpolated`` (``settle`` with the trials placed by interpolation,
``Protocol(search="interpolated")``).
``--models`` adds a small instance of every other model at the paper's z (seed 1): the
strategies of ``--model-strategies`` against that network's own tightest FIRE run. Reference:
the tightest finished plain-FIRE run of each size (W = 20: ftol 1e-13; 1e-14 is below the
round-off floor of the force 2-norm); where plain FIRE finished none (W = 50: at ftol 1e-12 a
near-critical trial exceeds its iteration cap, the bisection ends early and the sweep gives
no K_c), the tightest finished ``newton`` run, and the FIRE run is listed as unfinished. Timings are wall time on a
shared machine: noisy, compare evaluations too. Protocol reduced only in the sweep: K_c needs
its first two points, so critical_strain stops there.

Usage (one command, results cached in benchmarks/results/accuracy_vs_cost.json, so an
interrupted run resumes and ``--plot-only`` redraws):
    python benchmarks/accuracy_vs_cost.py [--W 20 50] [--seed 1] [--strategies fire:1e-12 ...]
        [--models mikado voronoi packing-2d packing-3d phantom]
Writes benchmarks/results/accuracy_vs_cost.md (table) and accuracy_vs_cost.png (plot).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from lmpfiber.physics.conventions import force_floor, shear_component
from lmpfiber.errors import ConvergenceError
from lmpfiber.models import generate, triangular
from lmpfiber.io.atomic import write_text_atomic
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.protocol import Protocol, critical_strain
from lmpfiber.provenance import code_digest

RESULTS = Path(__file__).parent / "results"
SIGMA_FLOOR = 1e-8

#: name -> (Minimizer keywords, Protocol keywords); names are ``family:ftol``.
FAMILIES = {
    "fire": (dict(style="fire", polish=None), {}),
    "cg": (dict(style="cg", line="backtrack", polish="fire"), {}),
    "cg-quadratic": (dict(style="cg", line="quadratic", polish="fire"), {}),
    "newton": (dict(style="fire", polish="newton"), {}),
    "settle": (dict(style="fire", polish="newton"), dict(settle=0.25)),
    "interpolated": (dict(style="fire", polish="newton"), dict(settle=0.25, search="interpolated")),
}
DEFAULT = ([f"{f}:{t:g}" for f in ("fire", "cg", "cg-quadratic") for t in (1e-8, 1e-10, 1e-12)]
           + ["newton:1e-10", "newton:1e-12", "settle:1e-12", "interpolated:1e-12"])
#: The small instance of every other model (seed 1), as ``generate`` keywords.
MODELS = {
    "mikado": dict(model="mikado", W=12, z=3.3),
    "voronoi": dict(model="voronoi", W=8, z=2.6),
    "packing-2d": dict(model="packing", W=8, z=3.3),
    "packing-3d": dict(model="packing", W=5, z=3.3, dim=3),
    "phantom": dict(model="triangular", W=16, z=3.3, phantom=True),
}
MODEL_STRATEGIES = ["fire:1e-10", "fire:1e-12", "cg-quadratic:1e-12", "newton:1e-12",
                    "settle:1e-12", "interpolated:1e-12"]


def minimizer(name: str) -> Minimizer:
    family, ftol = name.split(":")
    return Minimizer(ftol=float(ftol), **FAMILIES[family][0])


def run(net, name: str, protocol: Protocol) -> dict:
    """One critical_strain run; its result, cost and the bracketing sigma_s (sigma_xy, 3D
    sigma_xz); ``failed`` holds the ConvergenceError of a run that did not finish."""
    rows = []
    comp = f"sigma_{shear_component(net.dim)}"
    protocol = dataclasses.replace(protocol, **FAMILIES[name.split(":")[0]][1])
    t0, c0 = time.perf_counter(), time.process_time()
    settings = minimizer(name)
    made = {"code": code_digest(),
            "newton": [getattr(settings.ladder, k)
                       for k in ("first_cap", "max_cap", "style_budget")]}
    try:
        with LammpsShear(net, minimizer=settings) as sim:
            r = critical_strain(sim, protocol, on_step=rows.append)
    except ConvergenceError as err:
        return {"name": name, "failed": str(err).split(";")[0],
                "seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0,
                **made}
    seconds, cpu_seconds = time.perf_counter() - t0, time.process_time() - c0
    bracket = [(row["gamma"], row[comp]) for row in rows if row["phase"] == "bracketing"]
    return {"name": name, "gamma_c": r.gamma_c, "K_c": r.K_c, "seconds": seconds,
            "cpu_seconds": cpu_seconds, **made,
            "width": r.width, "bisections": r.bisections,
            "bisection_stop": r.bisection_stop and r.bisection_stop.split(";")[0],
            "sweep_stop": r.sweep_stop and r.sweep_stop.split(";")[0],
            "evaluations": int(sum(row["evaluations"] for row in rows)),
            "iterations": int(sum(row["iterations"] for row in rows)),
            "bracket": bracket}


def _reference_for(net, name: str) -> str:
    """``name``, or plain FIRE at the first decade above the network's force round-off floor
    (short Mikado bonds) when ``name``'s ftol is below it."""
    ftol = float(name.split(":")[1])
    floor = force_floor(net)
    return name if floor < ftol else f"fire:{10.0 ** np.ceil(np.log10(floor)):g}"


def errors(res: dict, ref: dict) -> dict:
    s = dict(res["bracket"])
    rel = [abs(s[g] - sr) / sr for g, sr in ref["bracket"] if sr > SIGMA_FLOOR and g in s]
    return {"gamma_c": abs(res["gamma_c"] - ref["gamma_c"]) / abs(ref["gamma_c"]),
            "K_c": abs(res["K_c"] - ref["K_c"]) / abs(ref["K_c"]),
            "sigma": max(rel) if rel else float("nan")}


def finished(res: dict) -> bool:
    """Did the run give gamma_c and K_c (no ConvergenceError, a finite K_c)?"""
    return "failed" not in res and np.isfinite(res["K_c"])


def reference_of(runs: dict) -> str | None:
    """The reference of one network: its tightest finished plain-FIRE run; if plain FIRE
    finished none, its tightest finished ``newton`` run."""
    for family in ("fire", "newton"):
        done = [n for n in runs if n.split(":")[0] == family and finished(runs[n])]
        if done:
            return min(done, key=lambda n: float(n.split(":")[1]))
    return None


def table(cache: dict) -> str:
    lines = ["| network | strategy | γc rel. err | Kc rel. err | σ rel. err | wall s | CPU s | "
             "evaluations | iterations |", "|---|---|---|---|---|---|---|---|---|"]
    for W, runs in sorted(cache.items(), key=_order):
        reference = reference_of(runs)
        if reference is None:
            continue
        ref = runs[reference]
        for name, res in sorted(runs.items(), key=lambda kv: kv[1]["seconds"]):
            if "failed" in res:
                lines.append(f"| {_label(W)} | {name} | failed: {res['failed']} | | | "
                             f"{res['seconds']:.1f} | {_cpu(res)} | | |")
                continue
            e = errors(res, ref)
            tag = " (reference)" if name == reference else ""
            if not finished(res):
                tag = " (unfinished: K_c not obtained)"
            lines.append(f"| {_label(W)} | {name}{tag} | {e['gamma_c']:.1e} | {e['K_c']:.1e} | "
                         f"{e['sigma']:.1e} | {res['seconds']:.1f} | {_cpu(res)} | "
                         f"{res['evaluations']} | {res['iterations']} |")
    return "\n".join(lines)


def _cpu(res: dict) -> str:
    """Process time of a run, '-' for entries older than that record."""
    return f"{res['cpu_seconds']:.1f}" if "cpu_seconds" in res else "-"


def provenance(cache: dict) -> str:
    """Which relaxation code made the newton-family rows: for each Newton ladder
    (newton_first, newton_maxiter, newton_after) and code digest recorded, the networks."""
    made: dict[str, list[str]] = {}
    for key, runs in sorted(cache.items(), key=_order):
        for name, res in runs.items():
            if FAMILIES[name.split(":")[0]][0]["polish"] == "newton":
                how = (f"ladder {tuple(res['newton'])}, code "
                       f"{res.get('code', 'not recorded')}")
                made.setdefault(how, [])
                if _label(key) not in made[how]:
                    made[how].append(_label(key))
    return "; ".join(f"{how}: {', '.join(nets)}" for how, nets in made.items())


def _order(item: tuple[str, dict]) -> tuple[int, str]:
    """Triangular sizes (keys "20", "50", ...) first, by W, then the other models."""
    key = item[0]
    return (int(key), "") if key.isdigit() else (10**9, key)


def _label(key: str) -> str:
    if key.isdigit():
        return f"triangular W={key}"
    kw = {k: v for k, v in MODELS[key].items() if k != "model"}
    return f"{key} " + " ".join(f"{k}={v}" for k, v in kw.items() if k not in ("phantom", "dim"))


def plot(cache: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from lmpfiber.analysis.style import write_figure
    fig, axes = plt.subplots(1, 3, figsize=(13, 5.2), constrained_layout=True)
    keys = sorted(cache, key=lambda k: _order((k, {})))
    markers = dict(zip(keys, "os^dvP*Xh"))
    colors = {f: f"C{i}" for i, f in enumerate(FAMILIES)}
    for W, runs in cache.items():
        reference = reference_of(runs)
        if reference is None:
            continue
        ref = runs[reference]
        for family in FAMILIES:
            pts = sorted((res["seconds"], errors(res, ref)) for n, res in runs.items()
                         if n.split(":")[0] == family and n != reference and finished(res))
            if not pts:
                continue
            t = [p[0] for p in pts]
            for ax, key in zip(axes, ("gamma_c", "K_c", "sigma")):
                err = [max(p[1][key], 1e-16) for p in pts]
                ax.loglog(t, err, marker=markers[W], color=colors[family], alpha=0.8)
    for ax, key in zip(axes, ("γc", "Kc", "σ (bracketing)")):
        ax.set_xlabel("wall time (s), shared 2-core machine")
        ax.set_ylabel(f"relative error of {key}")
        ax.axhline(1e-6, color="grey", lw=0.5, ls="--")
    handles = ([Line2D([], [], color=c, label=f) for f, c in colors.items()]
               + [Line2D([], [], color="k", ls="", marker=markers[k], label=_label(k))
                  for k in keys])
    fig.legend(handles=handles, loc="outside lower center", ncol=6, fontsize=8)
    fig.suptitle("critical_strain; reference: tightest finished FIRE run of each network "
                 "(else newton); "
                 "error 0 drawn at 1e-16; "
                 "points along a curve: ftol ladder")
    write_figure(fig, path, dpi=150)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--W", type=int, nargs="+", default=[20, 50])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--strategies", nargs="+", default=DEFAULT)
    ap.add_argument("--reference", default="fire:1e-13",
                    help="reference run, done first (the tightest finished FIRE run of a "
                         "network is its reference in the table, else its tightest newton run; "
                         "raised above the network's force round-off floor)")
    ap.add_argument("--models", nargs="*", default=[], choices=sorted(MODELS))
    ap.add_argument("--model-strategies", nargs="+", default=MODEL_STRATEGIES)
    ap.add_argument("--bisections", type=int, default=20)
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    RESULTS.mkdir(exist_ok=True)
    cache_path = RESULTS / "accuracy_vs_cost.json"
    cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    protocol = Protocol(bisections=args.bisections, settle=None)  # every trial converges
    jobs = [(str(W), lambda W=W: triangular(W=W, z=3.3, seed=args.seed), args.strategies)
            for W in args.W]
    jobs += [(m, lambda m=m: generate(seed=1, **MODELS[m]), args.model_strategies)
             for m in args.models]
    if not args.plot_only:
        for key, make, strategies in jobs:
            net = make()
            runs = cache.setdefault(key, {})
            reference = _reference_for(net, args.reference)
            for name in [reference] + [s for s in strategies if s != reference]:
                if name in runs:
                    continue
                runs[name] = res = run(net, name, protocol)
                print(f"{_label(key)} {name}: "
                      + (res["failed"] if "failed" in res else
                         f"gamma_c {res['gamma_c']:.12g} K_c {res['K_c']:.6g}")
                      + f" {res['seconds']:.1f} s", flush=True)
                write_text_atomic(cache_path, json.dumps(cache, indent=1))
    text = (f"Triangular z = 3.3, seed {args.seed} (other models: seed 1), `critical_strain` with "
            f"Protocol(bisections={args.bisections}) (K_c from the first two sweep points); "
            "reference: the tightest finished FIRE run of each network (marked; where plain FIRE "
            "finished none, W = 50, the tightest newton run; a run without K_c is marked "
            "unfinished). Errors are relative; sigma: "
            "max over the bracketing steps with sigma_xy > 1e-8 (sigma_xz in 3D; for settle the "
            "rigid bracketing step is a settled trial, its sigma within the settle bound). "
            "Reference ftol raised above the network's force round-off floor (Mikado). "
            "newton, settle and interpolated rows, by Newton ladder (newton_first, "
            f"newton_maxiter, newton_after) and code digest: {provenance(cache)}; "
            "delete cache entries to redo them. "
            "Wall and CPU (process) times on a shared "
            "2-core machine (noisy): compare evaluations too.\n\n" + table(cache) + "\n")
    write_text_atomic(RESULTS / "accuracy_vs_cost.md", text)
    plot(cache, RESULTS / "accuracy_vs_cost.png")
    print(text)


if __name__ == "__main__":
    main()
