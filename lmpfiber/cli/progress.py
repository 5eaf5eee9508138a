"""Progress bars of the commands (tqdm on stderr)."""

from __future__ import annotations

import sys
from typing import Callable

from tqdm import tqdm


def bar(total: int, desc: str, quiet: bool) -> tqdm:
    """A progress bar on stderr (none when ``quiet`` or stderr is not a terminal)."""
    return tqdm(total=total, desc=desc, disable=quiet or None, file=sys.stderr, leave=False)


def protocol_steps(progress: tqdm, trials: int) -> Callable[[dict], None]:
    """Protocol ``on_step`` callback advancing ``progress`` by one relaxed state. The total
    counts ``trials`` bisection trials per direction: bracketing steps (their number is not
    known ahead) and trials beyond ``trials`` add to it; the trials a direction does not use
    (an interpolated search, a bisection stop) leave it when that direction's sweep begins."""
    done: dict[int, int] = {}  # bisection trials so far, per direction
    swept: set[int] = set()

    def show(row: dict) -> None:
        d, phase = row["direction"], row["phase"]
        if phase == "bracketing":
            progress.total += 1
        elif phase == "bisection":
            done[d] = done.get(d, 0) + 1
            if done[d] > trials:
                progress.total += 1
        elif phase != "initial" and d not in swept:
            swept.add(d)
            progress.total -= max(0, trials - done.get(d, 0))
        progress.set_postfix_str(f"{row['direction']:+d} {row['phase']} "
                                 f"gamma={row['gamma']:.8g}", refresh=False)
        progress.update(1)
    return show
