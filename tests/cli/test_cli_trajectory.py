"""Trajectories on the command line: sample --dump, picture, movie."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from matplotlib import animation
from PIL import Image

from lmpfiber.analysis.movie import movie_path
from lmpfiber.analysis.nonaffine_field import nonaffine_field
from lmpfiber.analysis.trajectory_source import open_frames
from lmpfiber.cli import main
from lmpfiber.observables import bond_tensions, participation
from lmpfiber.records import read_record
from trajectories import sheared

SAMPLE = ["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "6", "--preset", "fast",
          "-q"]
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    """The same sample without and with a trajectory."""
    folder = tmp_path_factory.mktemp("sample")
    assert main(SAMPLE + ["-o", str(folder / "plain")]) == 0
    assert main(SAMPLE + ["-o", str(folder / "dumped"), "--dump",
                          str(folder / "traj" / "s.lammpstrj")]) == 0
    name = "triangular_W8_z3.3_seed6.json"
    return folder / "plain" / name, folder / "dumped" / name


def test_sample_dump_leaves_the_record_unchanged(records):
    plain, dumped = (read_record(p) for p in records)
    timing = ["seconds", "cpu_seconds"]
    pd.testing.assert_frame_equal(plain.table.drop(columns=timing),
                                  dumped.table.drop(columns=timing))
    entry = dumped.metadata["trajectory"]
    assert entry["dump"] == "../traj/s.lammpstrj" and entry["every"] == 1
    assert "trajectory" not in plain.metadata


def test_sample_frames_are_the_chosen_states(records):
    record = read_record(records[1])
    frames = open_frames(records[1])
    rows = json.loads(records[1].read_text())["trajectory"]["rows"]
    table = record.table
    assert len(frames) == len(rows) == frames.universe.trajectory.n_frames
    chosen = table.iloc[rows]
    assert set(chosen["phase"]) == {"initial", "bracketing", "sweep"}
    assert not chosen.loc[chosen["phase"] == "bracketing", "rigid"].any()
    for d in (1, -1):
        for phase in ("bracketing", "sweep"):
            run = table[(table["direction"] == d) & (table["phase"] == phase)]
            run = run[~run["rigid"]] if phase == "bracketing" else run
            assert list(chosen.index[(chosen["direction"] == d) & (chosen["phase"] == phase)]
                        ) == list(run.index)


def test_sample_frame_forces_give_the_record_psi(records):
    frames = open_frames(records[1])
    sweep = frames.info.index[frames.info["phase"] == "sweep"]
    assert len(sweep) >= 4
    for k in sweep:
        state = frames.state(int(k))
        from_positions = bond_tensions(state.network, state.positions, state.box)
        np.testing.assert_allclose(state.tensions, from_positions, rtol=0, atol=1e-12)
        assert participation(state.tensions) == frames.info["psi"][k]
        assert state.gamma == frames.info["gamma"][k]


def test_nonaffine_field_of_consecutive_states_is_the_record_dgamma(records, tmp_path):
    """Frames of consecutive states: their field's dGamma is the table's (Eq. 7)."""
    frames = open_frames(records[1])
    info = frames.info
    pairs = [k for k in range(len(info) - 1)
             if info["phase"][k] == info["phase"][k + 1] == "sweep"
             and info["direction"][k] == info["direction"][k + 1]]
    assert len(pairs) >= 4
    for k in pairs:
        field = nonaffine_field(frames.state(k), frames.state(k + 1))
        assert field.dGamma == pytest.approx(info["dGamma"][k + 1], rel=1e-9)
    for args, what in ((["--chains"], "force chains"), (["--nonaffine"], "nonaffine")):
        out = tmp_path / f"{args[0][2:]}.png"
        assert main(["picture", str(records[1]), *args, "-o", str(out), "--dpi", "50"]) == 0
        assert out.read_bytes()[:8] == PNG, what


def test_movie_of_a_w10_sweep(tmp_path, capsys):
    run = sheared(tmp_path)
    asked = tmp_path / "shear.mp4"
    assert main(["movie", str(run.dump), "--gamma-c", "0.27", "--every", "2", "--dpi", "40",
                 "-o", str(asked)]) == 0
    out, writer = movie_path(asked)
    assert f"{out}: 6 frames" in capsys.readouterr().err
    if writer == "pillow":
        assert out == asked.with_suffix(".gif")
        with Image.open(out) as gif:
            assert gif.n_frames == 6
    else:
        assert out.stat().st_size > 0


def test_movie_path_falls_back_to_gif(monkeypatch, tmp_path):
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    assert movie_path(tmp_path / "m.mp4") == (tmp_path / "m.gif", "pillow")
    assert movie_path(tmp_path / "m.gif") == (tmp_path / "m.gif", "pillow")
    monkeypatch.setattr(animation.writers, "is_available", lambda name: name == "ffmpeg")
    assert movie_path(tmp_path / "m.mp4") == (tmp_path / "m.mp4", "ffmpeg")


def test_picture_errors(tmp_path, capsys):
    run = sheared(tmp_path, W=8, gamma_max=0.1)
    out = str(tmp_path / "x.png")
    assert main(["picture", str(run.dump), "--nonaffine", "-o", out]) == 2
    assert "--pairs" in capsys.readouterr().err
    assert main(["picture", str(run.dump), "--nonaffine", "--pairs", "0:1,1:2", "-o", out]) == 0
    with pytest.raises(SystemExit):
        main(["picture", str(run.dump), "--nonaffine", "--pairs", "0-1", "-o", out])
    capsys.readouterr()
    with pytest.raises(SystemExit):  # refused when the command line is read
        main(["movie", str(run.dump), "-o", str(tmp_path / "m.avi")])
    assert "m.avi must end in .mp4, .gif" in capsys.readouterr().err
