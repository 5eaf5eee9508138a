"""``lmpfiber picture``: force chains of one frame (Fig. 3a) or nonaffine displacement
fields between frames (Fig. A5), from a trajectory or a sample record."""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from .options import FIGURE_SUFFIXES, add_frames_source, add_output


def frame_pairs(text: str) -> list[tuple[int, int]]:
    """'3:4,10:11' -> [(3, 4), (10, 11)]."""
    try:
        pairs = [tuple(int(k) for k in part.split(":")) for part in text.split(",")]
    except ValueError:
        pairs = []
    if not pairs or any(len(p) != 2 for p in pairs):
        raise argparse.ArgumentTypeError(f"--pairs must be frame pairs 'a:b,c:d', got {text!r}")
    return pairs


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("picture", help="force chains of a frame (paper Fig. 3a) or nonaffine "
                                       "displacements between frames (Fig. A5), as PNG, PDF, "
                                       "SVG, ...")
    add_frames_source(p)
    kind = p.add_mutually_exclusive_group(required=True)
    kind.add_argument("--chains", action="store_true",
                      help="bonds by tension (compression, zero force: grey) at --frame")
    kind.add_argument("--nonaffine", action="store_true",
                      help="nonaffine displacement arrows between --pairs of frames")
    p.add_argument("--frame", type=int, default=None,
                   help="frame of --chains (default: the critical state of a record, the "
                        "first frame above gamma_c, else the last frame)")
    p.add_argument("--pairs", type=frame_pairs, default=None,
                   help="frame pairs of --nonaffine, e.g. 3:4,10:11 (default: below, at and "
                        "above gamma_c, which needs gamma_c)")
    p.add_argument("--direction", type=int, choices=(1, -1), default=1,
                   help="shear direction of the default frames (default 1)")
    p.add_argument("--dpi", type=int, default=200, help="resolution (default 200)")
    add_output(p, "figure to write (.png, .pdf, .svg, ...: the format of its suffix)",
               suffixes=FIGURE_SUFFIXES)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    from ..analysis.trajectory_source import open_frames
    frames = open_frames(args.source, data=args.data, gamma_c=args.gamma_c)
    (_chains if args.chains else _nonaffine)(frames, args)


def _chains(frames, args: argparse.Namespace) -> None:
    from ..analysis.force_chains import force_chain_figure
    info = frames.info
    k = args.frame
    if k is None:
        above = info[(info["direction"] == args.direction) & (info["excess"] > 0)]
        k = int(above["frame"].iloc[0]) if len(above) else len(info) - 1
    state = frames.state(k)
    row = info.iloc[k]
    title = rf"frame {state.index}: $\gamma$ = {state.gamma:.6g}"
    if row["gamma_c"] == row["gamma_c"]:  # not NaN
        title += rf", $\gamma - \gamma_c$ = {state.gamma - row['gamma_c']:+.3g}"
    force_chain_figure(state, args.output, title=title, plane=args.plane, slab=args.slab,
                       dpi=args.dpi)
    print(f"{args.output}: force chains of frame {state.index}", file=sys.stderr)


def _nonaffine(frames, args: argparse.Namespace) -> None:
    from ..analysis.nonaffine_field import nonaffine_field, nonaffine_figure
    from ..analysis.trajectory_source import critical_pairs
    if args.pairs is not None:
        chosen = {f"frames {a} -> {b}": (a, b) for a, b in args.pairs}
    else:
        picks = critical_pairs(frames.info, args.direction)
        if not picks:
            raise ParameterError("--pairs", "no default frames below, at or above gamma_c "
                                            "(a trajectory needs --gamma-c): give --pairs")
        names = {"below": r"$\gamma < \gamma_c$", "at": r"$\gamma \approx \gamma_c$",
                 "above": r"$\gamma > \gamma_c$"}
        chosen = {names[k]: pair for k, pair in picks.items()}
    fields = [nonaffine_field(frames.state(a), frames.state(b)) for a, b in chosen.values()]
    nonaffine_figure(fields, args.output, labels=list(chosen), plane=args.plane,
                     slab=args.slab, dpi=args.dpi)
    print(f"{args.output}: nonaffine displacements, frames "
          f"{', '.join(f'{a}->{b}' for a, b in chosen.values())}", file=sys.stderr)
