"""The progress bar of a running study: samples done, failed, busy and left, and an ETA.

The bar counts predicted CPU seconds (:mod:`.cost`), not samples: each finished sample
advances it by its predicted cost, so tqdm's rate (predicted CPU seconds per wall second, all
workers together) and its remaining time weigh a W = 128 sample as what it costs, and stay
right while the largest samples run first.
"""

from __future__ import annotations

import math
import sys
from collections import Counter

from tqdm import tqdm

from .task import Outcome


class StudyProgress:
    """Callback ``(outcome, predicted cost)`` of :func:`~lmpfiber.studies.run_study` showing
    a tqdm bar on stderr (none when ``quiet`` or stderr is not a terminal)."""

    def __init__(self, name: str, costs: list[float], quiet: bool = False):
        known = [c for c in costs if math.isfinite(c)]
        self.fill = sum(known) / len(known) if known else 1.0  # an unknown cost: the mean
        self.left = len(costs)
        self.spent = 0.0  # predicted CPU seconds of the samples finished
        self.counts: Counter[str] = Counter()
        self.bar = tqdm(total=sum(self._cost(c) for c in costs), desc=name, unit="cpu-s",
                        disable=quiet or None, file=sys.stderr, leave=False,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                                   "[{elapsed}<{remaining}] {postfix}")
        self._show()

    def _cost(self, cost: float) -> float:
        return cost if math.isfinite(cost) else self.fill

    def _show(self) -> None:
        c = self.counts
        self.bar.set_postfix_str(f"done {c['done'] + c['skipped']}, failed {c['failed']}, "
                                 f"busy {c['busy']}, left {self.left}", refresh=False)

    def __call__(self, outcome: Outcome, cost: float) -> None:
        self.counts[outcome.status] += 1
        self.left -= 1
        self._show()
        self.spent += self._cost(cost)
        self.bar.update(self._cost(cost))

    def close(self) -> None:
        self.bar.close()
