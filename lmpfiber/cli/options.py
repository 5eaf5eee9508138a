"""Options shared by the commands, each read into the library's own settings objects.

A protocol or minimizer option left out takes the value of the command's default settings (a
preset for ``critical`` and ``sample``, :class:`Minimizer()` for ``shear``), so the command
line and the Python API share one source of defaults (:mod:`lmpfiber.protocol.presets`).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

from ..engines.lammps.minimizer import MIN_STYLES, POLISH_STYLES, Minimizer
from ..errors import ParameterError
from ..io.atomic import check_output
from ..models import MODELS
from ..protocol import PRESETS, SEARCHES, Protocol, preset


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2) instead of usage + message."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def number(flag: str, kind: Callable[[str], Any] = float, positive: bool = True):
    """argparse type: a number of ``kind`` (> 0 if ``positive``), errors naming ``flag``."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"{flag} must be {what}, got {text!r}") from None
        if positive and not value > 0:
            raise argparse.ArgumentTypeError(f"{flag} must be > 0, got {text}")
        return value
    return parse


#: Suffixes of the figures the commands write (matplotlib picks the format by suffix).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


def output(flag: str, *, folder: bool = False, suffixes: tuple[str, ...] | None = None):
    """argparse type: an output file (or ``folder``) that can be written, checked when the
    command line is read, before any computing (:func:`lmpfiber.io.atomic.check_output`)."""
    def parse(text: str) -> Path:
        try:
            return check_output(Path(text), flag, folder=folder, suffixes=suffixes)
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(exc.message) from None
    return parse


def add_output(p: argparse.ArgumentParser, what: str, *, folder: bool = False,
               suffixes: tuple[str, ...] | None = None) -> None:
    """The required ``-o/--output`` of a command (``what`` for its help)."""
    p.add_argument("-o", "--output", type=output("--output", folder=folder, suffixes=suffixes),
                   required=True, help=f"{what} (a missing folder is created)")


def settle_value(text: str) -> float | None:
    """--settle: 'off' / 'none', or a number (checked by Protocol)."""
    if text.lower() in ("off", "none"):
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--settle must be a number or 'off', got {text!r}"
                                         ) from None


#: Minimizer options: flag -> (Minimizer field, argparse type, help); None default = keep.
_MINIMIZER = {
    "--ftol": ("ftol", number("--ftol"), "force 2-norm tolerance (default: 1e-12, or 4 x "
                                         "the network's force round-off floor if larger)"),
    "--etol": ("etol", float, "energy tolerance (0: off)"),
    "--maxiter": ("maxiter", number("--maxiter", int), "iterations per step cap"),
    "--dt": ("dt", number("--dt"), "FIRE start timestep (default 0.05 sqrt(l0_min/mu))"),
}
#: Newton ladder options: flag -> (NewtonLadder field, argparse type, help).
_LADDER = {
    "--newton-ftol": ("handover_ftol", number("--newton-ftol"),
                      "force 2-norm where --polish newton first hands over to Newton"),
    "--newton-first": ("first_cap", number("--newton-first", int),
                       "iteration cap of the first Newton attempt, tripled after each failure"),
    "--newton-maxiter": ("max_cap", number("--newton-maxiter", int),
                         "iteration cap of the later Newton attempts"),
    "--newton-after": ("style_budget", number("--newton-after", int),
                       "--min iterations between Newton attempts, growing with their cap"),
}


def add_minimizer(p: argparse.ArgumentParser, default: Minimizer) -> None:
    """--min, --ftol, ..., --polish, the Newton ladder's options and --mu."""
    keep = argparse.SUPPRESS  # an option left out keeps the default's value
    p.add_argument("--min", dest="style", choices=MIN_STYLES, default=keep,
                   help=f"minimizer (default {default.style})")
    for flag, (name, kind, text) in _MINIMIZER.items():
        p.add_argument(flag, dest=name, type=kind, default=keep,
                       help=f"{text} (default {getattr(default, name)})")
    p.add_argument("--polish", choices=POLISH_STYLES + ("none",), default=keep,
                   help="continue an unconverged run with this min style, or 'newton': the "
                        f"FIRE -> Newton ladder (default {default.polish})")
    for flag, (name, kind, text) in _LADDER.items():
        p.add_argument(flag, dest=name, type=kind, default=keep, metavar=flag[2:].upper(),
                       help=f"{text} (default {getattr(default.ladder, name)})")
    p.add_argument("--mu", type=number("--mu"), default=1.0,
                   help="bond stretching modulus mu (default 1)")


def minimizer(args: argparse.Namespace, default: Minimizer) -> Minimizer:
    """``default`` with the minimizer options given on the command line."""
    given = _given(args, {**_MINIMIZER, "--min": ("style",), "--polish": ("polish",)})
    if given.get("polish") == "none":
        given["polish"] = None
    return replace(default, **given, ladder=replace(default.ladder, **_given(args, _LADDER)))


#: Protocol options: flag -> (Protocol field, argparse type, help).
_PROTOCOL = {
    "--dgamma": ("dgamma", number("--dgamma"), "bracketing strain step"),
    "--threshold": ("threshold", number("--threshold"), "rigid when |shear stress| >= threshold"),
    "--bisections": ("bisections", number("--bisections", int, False), "bisection steps"),
    "--gamma-max": ("gamma_max", number("--gamma-max"), "give up bracketing beyond this |gamma|"),
    "--retries": ("retries", number("--retries", int, False),
                  "extra relaxations of a step that did not converge"),
    "--excess-min": ("excess_min", number("--excess-min"), "smallest gamma - gamma_c of the sweep"),
    "--excess-max": ("excess_max", number("--excess-max"), "largest gamma - gamma_c of the sweep"),
    "--per-decade": ("per_decade", number("--per-decade", int, False),
                     "sweep points per decade; K_c comes from the first two"),
    "--settle": ("settle", settle_value, "declare a trial rigid once its stress has settled, "
                                         "factor in (0, 1); 'off': every trial converges"),
    "--search": ("search", None, "placement of the trials in the bracket: midpoints, or "
                                 "'interpolated' where the rigid branch crosses the threshold"),
}


def add_protocol(p: argparse.ArgumentParser) -> None:
    """--preset and the protocol's options, each overriding the preset."""
    p.add_argument("--preset", choices=sorted(PRESETS), default="paper",
                   help="protocol and relaxation preset (default paper: the paper's threshold "
                        "1e-9, 20 bisections, FIRE -> Newton ladder)")
    paper = preset("paper").protocol
    for flag, (name, kind, text) in _PROTOCOL.items():
        extra = {"choices": SEARCHES} if name == "search" else {"type": kind}
        p.add_argument(flag, dest=name, default=argparse.SUPPRESS, **extra,
                       help=f"{text} (paper: {getattr(paper, name)})")


def protocol(args: argparse.Namespace) -> Protocol:
    """The preset's protocol with the protocol options given on the command line."""
    return replace(preset(args.preset).protocol, **_given(args, _PROTOCOL))


def _given(args: argparse.Namespace, options: dict) -> dict[str, Any]:
    """The fields of ``options`` given on the command line (the others are not in ``args``)."""
    return {name: getattr(args, name) for name, *_ in options.values() if hasattr(args, name)}


def add_model(p: argparse.ArgumentParser) -> None:
    """model, --W, --z, --seed and every registered model's own options."""
    p.add_argument("model", choices=sorted(MODELS), help="network model")
    p.add_argument("--W", type=int, required=True,
                   help="system size: box side in length units (triangular: lattice size)")
    p.add_argument("--z", type=float, default=None,
                   help="target connectivity, mikado: over crosslinks (default: no dilution)")
    p.add_argument("--seed", type=int, required=True, help="random seed")
    seen = set()
    for m in MODELS.values():
        for option in m.options:
            if option.dest in seen:
                continue
            seen.add(option.dest)
            if option.type is None:
                p.add_argument(option.cli_flag, dest=option.dest, action="store_true",
                               help=option.help)
            else:
                p.add_argument(option.cli_flag, dest=option.dest, type=option.type,
                               choices=option.choices, default=None, help=option.help)


def model_params(args: argparse.Namespace) -> dict[str, Any]:
    """Generator keywords of ``args.model``; an option of another model is a
    :class:`ParameterError`."""
    params = {"W": args.W, "seed": args.seed, "z": args.z}
    own = {o.dest: o for o in MODELS[args.model].options}
    for m in MODELS.values():
        for option in m.options:
            value = getattr(args, option.dest)
            if value is None or value is False:
                continue
            if option.dest not in own:
                takers = [n for n, mm in MODELS.items() if option in mm.options]
                raise ParameterError(option.cli_flag, f"is an option of {', '.join(takers)}, "
                                                      f"not of {args.model}")
            params[option.keyword] = not value if option.invert else value
    return params


def add_data(p: argparse.ArgumentParser) -> None:
    """A LAMMPS data file and --dim."""
    p.add_argument("data", type=Path, help="LAMMPS data file (atom_style bond, harmonic bonds)")
    p.add_argument("--dim", type=int, choices=(2, 3), default=None,
                   help="dimension (default: 2 when all atoms share one z)")


def add_dump(p: argparse.ArgumentParser, what: str) -> None:
    """--dump and --dump-every: a trajectory of relaxed states (``what`` says which)."""
    p.add_argument("--dump", type=output("--dump"), default=None, metavar="TRAJ.lammpstrj",
                   help=f"write a trajectory of {what}: TRAJ.lammpstrj (atoms), "
                        "TRAJ.bonds.lammpstrj (bond lengths and forces), TRAJ.frames.txt "
                        "(gamma, energy, stress, box per frame) and TRAJ.data (the network)")
    p.add_argument("--dump-every", type=number("--dump-every", int), default=1, metavar="K",
                   help="a frame of every K-th of those states, the first included (default 1)")


def axes_pair(flag: str):
    """argparse type: two coordinate axes, e.g. 'x,z' -> (0, 2)."""
    def parse(text: str) -> tuple[int, int]:
        names = tuple(a.strip() for a in text.split(","))
        if len(names) != 2 or not set(names) <= set("xyz") or names[0] == names[1]:
            raise argparse.ArgumentTypeError(f"{flag} must be two different axes of x, y, z "
                                             f"such as 'x,z', got {text!r}")
        return tuple("xyz".index(a) for a in names)
    return parse


def number_pair(flag: str):
    """argparse type: two numbers 'lo,hi' with lo < hi."""
    def parse(text: str) -> tuple[float, float]:
        try:
            lo, hi = (float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be two numbers 'lo,hi', got "
                                             f"{text!r}") from None
        if not lo < hi:
            raise argparse.ArgumentTypeError(f"{flag} needs lo < hi, got {text!r}")
        return lo, hi
    return parse


def add_frames_source(p: argparse.ArgumentParser) -> None:
    """A trajectory or sample record, --data, --gamma-c and the 3D view (--plane, --slab)."""
    p.add_argument("source", type=Path,
                   help="sample record (<stem>.json written with --dump) or trajectory "
                        "(TRAJ.lammpstrj)")
    p.add_argument("--data", type=Path, default=None,
                   help="data file of a trajectory (default TRAJ.data)")
    p.add_argument("--gamma-c", type=float, default=None,
                   help="critical strain of a trajectory (a record has its own)")
    p.add_argument("--plane", type=axes_pair("--plane"), default=None,
                   help="3D: draw the projection onto these two axes (e.g. x,z: the shear "
                        "plane)")
    p.add_argument("--slab", type=number_pair("--slab"), default=None, metavar="LO,HI",
                   help="3D: only what lies in LO <= third axis < HI (a slice)")
