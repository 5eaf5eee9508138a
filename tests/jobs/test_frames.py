"""Which states of a sample become frames (jobs/frames.py), on the rows a run reports."""

from __future__ import annotations

import pytest

from lmpfiber.errors import ParameterError
from lmpfiber.jobs.frames import SampleFrames


class Engine:
    """Counts the frames asked for."""

    def __init__(self):
        self.frames = 0

    def write_frame(self) -> int:
        self.frames += 1
        return self.frames - 1


def rows(runs: list[tuple[int, str, int, bool]]) -> list[dict]:
    """(direction, phase, count, rigid) runs as the rows a run reports, in order."""
    return [{"direction": d, "phase": p, "rigid": r} for d, p, n, r in runs for _ in range(n)]


CENTRAL = rows([(0, "initial", 1, False), (1, "bracketing", 5, False), (1, "bracketing", 1, True),
                (1, "bisection", 4, False), (1, "sweep", 5, True), (-1, "bracketing", 3, False),
                (-1, "bracketing", 1, True), (-1, "bisection", 4, False), (-1, "sweep", 4, True)])


@pytest.mark.parametrize("every, expect", [
    (1, [0, 1, 2, 3, 4, 5, 11, 12, 13, 14, 15, 16, 17, 18, 24, 25, 26, 27]),
    (2, [0, 1, 3, 5, 11, 13, 15, 16, 18, 24, 26])])
def test_central_sample_frames(every, expect):
    seen = []
    frames = SampleFrames(Engine(), every, on_step=seen.append)
    for row in CENTRAL:
        frames(row)
    assert frames.rows == expect and frames.engine.frames == len(expect)
    assert seen == CENTRAL  # every row is passed on


def test_bending_sample_frames_are_the_bending_runners():
    central = rows([(0, "initial", 1, False), (1, "bracketing", 3, False),
                    (1, "bisection", 2, False), (1, "sweep", 2, True)])
    bending = rows([(0, "initial", 1, False), (1, "below", 4, False), (1, "above", 3, True)])
    frames = SampleFrames(Engine(), 3, bending=True)
    for row in central + bending:
        frames(row)
    assert frames.rows == [0, 1, 4, 5]  # rows of the bending table: 0 | 1..4 | 5..7


def test_every_is_checked():
    with pytest.raises(ParameterError) as err:
        SampleFrames(Engine(), 0)
    assert err.value.name == "dump_every"
