"""Command line: a thin argparse layer over the library. Errors are one line, exit code 2."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import LmpfiberError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one-line errors instead of usage + message
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_float(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return value
    return parse


#: ``--settle`` default of critical and sample (the library's Protocol default is off).
CLI_SETTLE = 0.25


def parse_settle(text: str) -> float | None:
    """--settle: 'off' / 'none', or a number (checked by Protocol)."""
    if text.lower() in ("off", "none"):
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--settle must be a number or 'off', got {text!r}"
                                         ) from None


def _add_minimizer(p: argparse.ArgumentParser, polish: str | None = None) -> None:
    """Minimizer options; ``polish`` is the default of --polish (None: the Minimizer's)."""
    from ..engines.lammps.minimizer import MIN_STYLES, POLISH_STYLES, Minimizer
    d = Minimizer()
    polish = d.polish if polish is None else polish
    p.add_argument("--min", dest="style", default=d.style, choices=MIN_STYLES,
                   help=f"minimizer (default {d.style})")
    p.add_argument("--ftol", type=_positive_float("--ftol"), default=d.ftol,
                   help="force 2-norm tolerance (default: 1e-12, or 4 x the network's "
                        "force round-off floor if larger)")
    p.add_argument("--etol", type=float, default=d.etol, help="energy tolerance (default 0: off)")
    p.add_argument("--maxiter", type=int, default=d.maxiter, help="iterations per step cap")
    p.add_argument("--dt", type=_positive_float("--dt"), default=None,
                   help="FIRE start timestep (default 0.05 sqrt(l0_min/mu))")
    p.add_argument("--polish", default=polish, choices=POLISH_STYLES + ("none",),
                   help=f"continue an unconverged run with this min style, or 'newton': --min "
                        f"to --newton-ftol then the exact Newton polish (default {polish})")
    p.add_argument("--newton-ftol", type=_positive_float("--newton-ftol"),
                   default=d.newton_ftol,
                   help=f"force 2-norm where --polish newton hands over (default {d.newton_ftol:g})")
    p.add_argument("--newton-first", type=int, default=d.newton_first,
                   help=f"iteration cap of the first Newton attempt of a relaxation, tripled "
                        f"after each failed one (default {d.newton_first})")
    p.add_argument("--newton-maxiter", type=int, default=d.newton_maxiter,
                   help=f"iteration cap of the later Newton attempts (default {d.newton_maxiter})")
    p.add_argument("--newton-after", type=int, default=d.newton_after,
                   help="--min iterations before each Newton attempt, growing with the "
                        f"attempt cap (default {d.newton_after})")
    p.add_argument("--mu", type=_positive_float("--mu"), default=1.0,
                   help="bond stretching modulus mu (default 1)")


def _minimizer(args):
    from ..engines.lammps.minimizer import Minimizer
    return Minimizer(style=args.style, ftol=args.ftol, etol=args.etol, maxiter=args.maxiter,
                     dt=args.dt, polish=None if args.polish == "none" else args.polish,
                     newton_ftol=args.newton_ftol, newton_first=args.newton_first,
                     newton_maxiter=args.newton_maxiter, newton_after=args.newton_after)


#: Model options: argparse dest -> (generator keyword, models taking it).
_MODEL_OPTIONS = {"no_cut": ("cut", ("triangular",)), "phantom": ("phantom", ("triangular",)),
                  "density": ("density", ("mikado",)), "length": ("length", ("mikado",)),
                  "min_segment": ("min_segment", ("mikado",)), "dim": ("dim", ("packing",))}


def _add_model_options(p: argparse.ArgumentParser) -> None:
    """--no-cut ... --dim: the options of some models (see :data:`_MODEL_OPTIONS`)."""
    p.add_argument("--no-cut", action="store_true", help="triangular: keep system-spanning fibers")
    p.add_argument("--phantom", action="store_true", help="triangular: phantomize (z <= 4)")
    p.add_argument("--density", type=float, default=None,
                   help="mikado: line density N L^2 / W^2 (default 7)")
    p.add_argument("--length", type=float, default=None,
                   help="mikado: fiber length L < W/2 (default density / sqrt(pi))")
    p.add_argument("--min-segment", type=float, default=None,
                   help="mikado: merge crosslinks closer than this along a fiber")
    p.add_argument("--dim", type=int, choices=(2, 3), default=None,
                   help="packing: dimension (default 2)")


def _model_kwargs(args) -> dict:
    """Generator keywords of ``args.model`` from the parsed options; an option given for a
    model that does not take it is a :class:`ParameterError`."""
    from ..errors import ParameterError
    kwargs = {"W": args.W, "seed": args.seed, "z": args.z}
    for dest, (keyword, models) in _MODEL_OPTIONS.items():
        value = getattr(args, dest)
        if value is None or value is False:
            continue
        if args.model not in models:
            raise ParameterError(f"--{dest.replace('_', '-')}", f"is an option of "
                                 f"{', '.join(models)}, not of {args.model}")
        kwargs[keyword] = not value if dest == "no_cut" else value
    return kwargs


def cmd_generate(args) -> None:
    from ..models import generate
    from ..io import write_data
    kwargs = _model_kwargs(args)
    net = generate(args.model, **kwargs)
    options = " ".join(f"{k}={v}" for k, v in kwargs.items())
    write_data(net, args.output, mu=1.0, title=f"lmpfiber {args.model} {options}")
    print(f"{args.output}: {net}", file=sys.stderr)


def cmd_draw(args) -> None:
    from ..io import read_data
    from ..analysis.snapshot import snapshot
    net = read_data(args.data, dim=args.dim)
    values = {"none": None, "fiber": net.fibers, "l0": net.rest_lengths}[args.color_by]
    snapshot(net, args.output, values=values, label=None if values is None else args.color_by,
             cmap="tab20" if args.color_by == "fiber" else "viridis", title=args.data.name,
             dpi=args.dpi)
    print(f"{args.output}: {net}", file=sys.stderr)


def cmd_shear(args) -> None:
    from ..io import read_data
    from ..io.atomic import atomic_path
    from ..engines.lammps import LammpsShear
    from ..protocol.quasistatic import strain_grid, sweep
    net = read_data(args.data, dim=args.dim)
    grid = strain_grid(args.gamma_max, args.dgamma)
    bar = _progress(len(grid), "shear", args.quiet)
    with LammpsShear(net, minimizer=_minimizer(args), mu=args.mu, kappa=args.kappa) as sim:
        table = sweep(sim, grid, progress=lambda row: bar.update(1))
    bar.close()
    with atomic_path(args.output) as tmp:
        table.to_csv(tmp, index=False, float_format="%.17g")
    bad = int((~table["converged"]).sum())
    print(f"{args.output}: {len(table)} steps, {bad} not converged", file=sys.stderr)


def cmd_templates(args) -> None:
    from ..engines.lammps.decks import template_dir
    print(template_dir())


# -- the paper's protocol (lmpfiber.protocol): critical, sample, plot ----------------------------
def _add_protocol(p: argparse.ArgumentParser) -> None:
    from ..protocol import SEARCHES, Protocol
    d = Protocol()
    p.add_argument("--dgamma", type=_positive_float("--dgamma"), default=d.dgamma,
                   help=f"bracketing strain step (default {d.dgamma:g})")
    p.add_argument("--threshold", type=_positive_float("--threshold"), default=d.threshold,
                   help=f"rigid when |shear stress| >= threshold (default {d.threshold:g})")
    p.add_argument("--bisections", type=int, default=d.bisections,
                   help=f"bisection steps (default {d.bisections})")
    p.add_argument("--gamma-max", type=_positive_float("--gamma-max"), default=d.gamma_max,
                   help=f"give up bracketing beyond this |gamma| (default {d.gamma_max:g})")
    p.add_argument("--retries", type=int, default=d.retries,
                   help=f"extra relaxations of a step that did not converge (default {d.retries})")
    p.add_argument("--excess-min", type=_positive_float("--excess-min"), default=d.excess_min,
                   help=f"smallest gamma - gamma_c of the sweep (default {d.excess_min:g})")
    p.add_argument("--excess-max", type=_positive_float("--excess-max"), default=d.excess_max,
                   help=f"largest gamma - gamma_c of the sweep (default {d.excess_max:g})")
    p.add_argument("--per-decade", type=int, default=d.per_decade,
                   help=f"sweep points per decade (default {d.per_decade}); K_c comes from "
                        "the first two")
    p.add_argument("--settle", type=parse_settle, default=CLI_SETTLE,
                   help="declare a bracketing/bisection trial rigid once its stress has "
                        f"settled, factor in (0, 1) (default {CLI_SETTLE:g}, measured faster "
                        "at equal gamma_c, see README); 'off': every trial converges")
    p.add_argument("--search", choices=SEARCHES, default=d.search,
                   help="placement of the trials in the bracket: midpoints, or 'interpolated' "
                        "where the rigid branch crosses the threshold (same final width in "
                        f"fewer trials near gamma_c, see README; default {d.search})")


def _protocol(args):
    from ..protocol import Protocol
    names = ("dgamma", "threshold", "bisections", "gamma_max", "retries", "excess_min",
             "excess_max", "per_decade", "settle", "search")
    return Protocol(**{n: getattr(args, n) for n in names})


def cmd_critical(args) -> None:
    import json
    from ..io import read_data
    from ..engines.lammps import LammpsShear
    from ..protocol import critical_strain
    protocol = _protocol(args)
    net = read_data(args.data, dim=args.dim)
    bar = _progress(1 + protocol.bisections + 2, Path(args.data).stem, args.quiet)
    try:
        with LammpsShear(net, minimizer=_minimizer(args), mu=args.mu) as sim:
            result = critical_strain(sim, protocol, direction=-1 if args.negative else 1,
                                     on_step=_show(bar, protocol.bisections),
                                     journal=args.journal)
    finally:
        bar.close()
    print(json.dumps({"data": str(args.data), **result.as_dict()}))


def _sample_stem(model: str, kwargs: dict) -> str:
    """Record name of a sample, e.g. ``triangular_W20_z3.3_seed3`` (+ ``_phantomTrue`` ...)."""
    z = "full" if kwargs["z"] is None else f"{kwargs['z']:g}"
    extra = "".join(f"_{k}{v}" for k, v in kwargs.items() if k not in ("W", "z", "seed"))
    return f"{model}_W{kwargs['W']}_z{z}_seed{kwargs['seed']}{extra}"


def cmd_sample(args) -> None:
    from contextlib import ExitStack
    from dataclasses import asdict, replace
    from ..models import generate
    from ..engines.lammps import LammpsShear, lammps_version
    from ..protocol import run_bending_sample, run_sample
    from ..jobs import bending_metadata, sample_metadata
    from ..records import record_exists, write_record
    protocol = _protocol(args)
    minimizer = _minimizer(args)
    kwargs = _model_kwargs(args)
    bending = args.kappa != 0
    stem = _sample_stem(args.model, kwargs) + (f"_kappa{args.kappa:g}" if bending else "")
    path = args.output / f"{stem}.json"
    journal = args.output / f"{stem}.journal"  # resumes a killed run; gone once recorded
    if record_exists(path) and not args.force:
        journal.unlink(missing_ok=True)  # left by a kill between record and clean-up
        print(f"{path}: record exists, skipped (--force to redo)", file=sys.stderr)
        return
    if args.force:
        journal.unlink(missing_ok=True)
    model = {"model": args.model, **kwargs}
    net = generate(**model)
    n = len(protocol.excess_strains())
    per_direction = protocol.bisections + (2 + 2 * n if bending else n)
    bar = _progress(1 + int(bending) + 2 * per_direction, path.stem, args.quiet)
    show = _show(bar, protocol.bisections)

    engine = {"name": "lammps", "lammps_version": lammps_version(), "mu": args.mu,
              "minimizer": asdict(minimizer)}
    with ExitStack() as stack:
        if bending:  # the Newton polish is central-force only: FIRE polish for the sweeps
            bend_min = replace(minimizer, polish="fire") if minimizer.polish == "newton" \
                else minimizer
            bend = stack.enter_context(LammpsShear(net, minimizer=bend_min, mu=args.mu,
                                                   kappa=args.kappa))
            engine["bending_minimizer"] = asdict(bend_min)
        sim = stack.enter_context(LammpsShear(net, minimizer=minimizer, mu=args.mu))
        engine["ftol"] = sim.ftol  # the tolerance used (minimizer ftol None: the default)
        args.output.mkdir(parents=True, exist_ok=True)
        run = run_bending_sample(sim, bend, protocol, on_step=show, journal=journal) \
            if bending else run_sample(sim, protocol, on_step=show, journal=journal)
    bar.close()
    metadata = bending_metadata if bending else sample_metadata
    write_record(path, run.table, metadata(run, network=net, model=model, protocol=protocol,
                                           engine=engine))
    journal.unlink(missing_ok=True)
    c = run.critical
    what = f"kappa~ = {run.kappa_reduced:.3g}, central-force " if bending else ""
    seconds = run.seconds["total"] if bending else run.seconds
    print(f"{path}: {what}gamma_c = {c[1].gamma_c:.9g} / {c[-1].gamma_c:.9g}, K_c = "
          f"{c[1].K_c:.4g} / {c[-1].K_c:.4g} (positive / negative), {seconds:.1f} s",
          file=sys.stderr)


def cmd_plot(args) -> None:
    from ..analysis.sample_plots import plot_bending, plot_record
    from ..records import read_record
    records = [read_record(path) for path in args.records]
    if len(records) == 1 and records[0].kappa == 0:
        plot_record(records[0], args.output)
    else:
        plot_bending(records, args.output)
    print(f"{args.output}: written", file=sys.stderr)


def _add_protocol_commands(sub) -> None:
    from ..models import MODELS
    c = sub.add_parser("critical", help="critical strain by step-wise shear and bisection; "
                                        "prints one JSON object")
    c.add_argument("data", type=Path, help="LAMMPS data file (atom_style bond, harmonic bonds)")
    c.add_argument("--negative", action="store_true", help="shear in the negative direction")
    c.add_argument("--dim", type=int, choices=(2, 3), default=None,
                   help="dimension (default: 2 when all atoms share one z)")
    _add_protocol(c)
    _add_minimizer(c, polish="newton")
    c.add_argument("--journal", type=Path, default=None,
                   help="journal file: a killed run given the same file resumes where it "
                        "stopped; kept afterwards (default: none)")
    c.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    c.set_defaults(func=cmd_critical)

    s = sub.add_parser("sample", help="generate a network, find gamma_c both ways, sweep from "
                                      "it and write the sample record")
    s.add_argument("model", choices=sorted(MODELS), help="network model")
    s.add_argument("--W", type=int, required=True, help="system size")
    s.add_argument("--z", type=float, default=None,
                   help="target connectivity (mikado: over crosslinks)")
    s.add_argument("--seed", type=int, required=True, help="random seed")
    _add_model_options(s)
    _add_protocol(s)
    _add_minimizer(s, polish="newton")
    s.add_argument("--kappa", type=float, default=0.0,
                   help="bending rigidity along fibers, energy x length (default 0: central "
                        "forces). > 0: central-force gamma_c first, then sweeps below and above "
                        "it with bending (FIRE polish instead of newton); stem gets _kappa<K>")
    s.add_argument("-o", "--output", type=Path, required=True, help="folder of the records")
    s.add_argument("--force", action="store_true", help="redo a sample whose record exists")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sample)

    p = sub.add_parser("plot", help="one sample: E, sigma, K vs gamma - gamma_c and psi vs "
                                    "gamma; several or bending records of one network: K vs "
                                    "|gamma - gamma_c| per kappa (PNG)")
    p.add_argument("records", type=Path, nargs="+", help="sample records (<stem>.json)")
    p.add_argument("-o", "--output", type=Path, required=True, help="PNG file to write")
    p.set_defaults(func=cmd_plot)


def _progress(total: int, desc: str, quiet: bool):
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, disable=quiet or None, file=sys.stderr, leave=False)


def _show(bar, trials: int):
    """Protocol ``on_step`` callback advancing ``bar`` by one relaxed state. The total counts
    ``trials`` bisection trials per direction: bracketing steps (their number is not known
    ahead) and trials beyond ``trials`` add to it; the trials a direction does not use (an
    interpolated search, a bisection stop) leave it when that direction's sweep begins."""
    done: dict[int, int] = {}  # bisection trials so far, per direction
    swept: set[int] = set()

    def show(row: dict) -> None:
        d, phase = row["direction"], row["phase"]
        if phase == "bracketing":
            bar.total += 1
        elif phase == "bisection":
            done[d] = done.get(d, 0) + 1
            if done[d] > trials:
                bar.total += 1
        elif phase != "initial" and d not in swept:
            swept.add(d)
            bar.total -= max(0, trials - done.get(d, 0))
        bar.set_postfix_str(f"{row['direction']:+d} {row['phase']} gamma={row['gamma']:.8g}",
                            refresh=False)
        bar.update(1)
    return show


def build_parser() -> argparse.ArgumentParser:
    from ..models import MODELS
    parser = _Parser(prog="lmpfiber", description="Athermal fiber networks with LAMMPS.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    g = sub.add_parser("generate", help="build a network and write a LAMMPS data file")
    g.add_argument("model", help=f"network model: {', '.join(sorted(MODELS))}")
    g.add_argument("--W", type=int, required=True,
                   help="system size: box side in length units (triangular: lattice size)")
    g.add_argument("--z", type=float, default=None,
                   help="target connectivity, mikado: over crosslinks (default: no dilution)")
    g.add_argument("--seed", type=int, required=True, help="random seed")
    _add_model_options(g)
    g.add_argument("-o", "--output", type=Path, required=True, help="data file to write")
    g.set_defaults(func=cmd_generate)

    s = sub.add_parser("shear", help="quasi-static simple shear sweep of a data file")
    s.add_argument("data", type=Path, help="LAMMPS data file (atom_style bond, harmonic bonds)")
    s.add_argument("--gamma-max", type=float, required=True, help="final strain (sign = direction)")
    s.add_argument("--dgamma", type=_positive_float("--dgamma"), default=0.01,
                   help="strain step (default 0.01)")
    s.add_argument("--dim", type=int, choices=(2, 3), default=None,
                   help="dimension (default: 2 when all atoms share one z)")
    s.add_argument("--kappa", type=float, default=0.0,
                   help="bending rigidity along fibers, energy x length (default 0: central "
                        "forces, no angle terms)")
    _add_minimizer(s)
    s.add_argument("-o", "--output", type=Path, required=True, help="CSV table to write")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_shear)

    t = sub.add_parser("templates", help="print the folder of the LAMMPS input decks")
    t.set_defaults(func=cmd_templates)

    d = sub.add_parser("draw", help="PNG snapshot of a data file, bonds through the periodic box")
    d.add_argument("data", type=Path, help="LAMMPS data file (atom_style bond, harmonic bonds)")
    d.add_argument("--dim", type=int, choices=(2, 3), default=None,
                   help="dimension (default: 2 when all atoms share one z)")
    d.add_argument("--color-by", choices=("none", "fiber", "l0"), default="none",
                   help="bond colour: none, fiber id or rest length (default none)")
    d.add_argument("--dpi", type=int, default=200, help="resolution (default 200)")
    d.add_argument("-o", "--output", type=Path, required=True, help="PNG file to write")
    d.set_defaults(func=cmd_draw)
    _add_protocol_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (LmpfiberError, FileNotFoundError) as exc:
        print(f"lmpfiber {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
