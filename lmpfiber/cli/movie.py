"""``lmpfiber movie``: the force chains of every frame of a trajectory, as an animation."""

from __future__ import annotations

import argparse
import sys

from .options import add_frames_source, add_output, number


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("movie", help="animation of a trajectory's force chains (mp4 with "
                                     "ffmpeg, else GIF)")
    add_frames_source(p)
    p.add_argument("--direction", type=int, choices=(1, -1), default=None,
                   help="only the frames of this shear direction (default all)")
    p.add_argument("--every", type=number("--every", int), default=1,
                   help="every K-th frame (default 1)")
    p.add_argument("--fps", type=number("--fps"), default=4.0, help="frames per second (4)")
    p.add_argument("--dpi", type=number("--dpi", int), default=100, help="resolution (100)")
    add_output(p, "movie: .mp4 (ffmpeg; a .gif of the same name without it) or .gif",
               suffixes=(".mp4", ".gif"))
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    from ..analysis.movie import shear_movie
    from ..analysis.trajectory_source import open_frames
    frames = open_frames(args.source, data=args.data, gamma_c=args.gamma_c)
    info = frames.info
    if args.direction is not None:
        info = info[info["direction"].isin((0, args.direction))]
    info = info.iloc[::args.every]
    states = [frames.state(int(k)) for k in info["frame"]]
    out = shear_movie(states, info, args.output, fps=args.fps, dpi=args.dpi,
                      plane=args.plane, slab=args.slab)
    print(f"{out}: {len(states)} frames", file=sys.stderr)
