"""Outputs: one rule for folders (a missing one is created), every output checked before any
computing, figures written in the format of their suffix, the shear grid ending at gamma_max,
and what the command line prints on Ctrl-C and on an operating-system error."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lmpfiber.analysis.sample_plots import plot_record
from lmpfiber.analysis.style import write_figure
from lmpfiber.cli import main
from lmpfiber.cli import shear as shear_command
from lmpfiber.errors import ParameterError
from lmpfiber.io import read_data, write_data
from lmpfiber.io.atomic import atomic_path, check_output
from lmpfiber.models import triangular
from lmpfiber.protocol import strain_grid
from lmpfiber.records import Record, write_record

MAGIC = {".png": b"\x89PNG", ".pdf": b"%PDF", ".svg": b"<?xml"}


@pytest.fixture
def unwritable(tmp_path):
    """A folder no file can be created in: a read-only one, or (root ignores permission
    bits) /sys."""
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    for folder in (locked, Path("/sys")):
        try:
            os.close(tempfile.mkstemp(dir=folder)[0])
        except OSError:
            yield folder
            break
    else:
        pytest.skip("no unwritable folder on this machine")
    locked.chmod(0o755)


def test_check_output(tmp_path, unwritable):
    assert check_output(tmp_path / "a" / "b" / "c.csv") == tmp_path / "a" / "b" / "c.csv"
    assert not (tmp_path / "a").exists()  # checking creates nothing
    for path, kwargs, message in [
            (tmp_path, {}, "is a folder; name a file"),
            (tmp_path / "f" / "x.csv", {}, "f is a file, not a folder"),
            (tmp_path / "f", {"folder": True}, "is a file, not a folder"),
            (tmp_path / "x.doc", {"suffixes": (".png",)}, "must end in .png"),
            (unwritable / "x.csv", {}, "is not writable")]:
        (tmp_path / "f").write_text("")
        with pytest.raises(ParameterError, match=message) as info:
            check_output(path, "--output", **kwargs)
        assert info.value.name == "--output"


def test_writers_create_missing_folders_atomically(tmp_path):
    net = triangular(W=8, seed=1)
    deep = tmp_path / "a" / "b" / "n.data"
    write_data(net, deep)
    assert read_data(deep) == net
    record = write_record(tmp_path / "c" / "r.json", pd.DataFrame({"x": [1.0]}), {})
    assert record.exists()
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "d" / "t.txt") as tmp:
        tmp.write_text("half")
        raise RuntimeError
    assert list((tmp_path / "d").iterdir()) == []  # neither the file nor its temporary


def _record() -> Record:
    rows = []
    for d in (1, -1):
        for k, excess in enumerate(np.logspace(-4, -1, 4)):
            rows.append({"direction": d, "phase": "sweep", "gamma": d * (0.2 + excess),
                         "gamma_c": d * 0.2, "excess": excess, "energy": excess ** 2,
                         "sigma_xy": d * excess, "K": 0.1 + k, "psi": 0.3})
    return Record(pd.DataFrame(rows), {"network": {"model": "triangular", "dim": 2}})


@pytest.mark.parametrize("suffix", sorted(MAGIC))
def test_figures_take_the_format_of_their_suffix(tmp_path, suffix):
    path = tmp_path / f"fig{suffix}"
    plot_record(_record(), path)
    assert path.read_bytes().startswith(MAGIC[suffix])
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]
    assert main(["draw", str(_data(tmp_path)), "-o", str(tmp_path / f"d{suffix}")]) == 0
    assert (tmp_path / f"d{suffix}").read_bytes().startswith(MAGIC[suffix])


def _data(tmp_path):
    path = tmp_path / "n.data"
    if not path.exists():
        write_data(triangular(W=6, seed=1), path)
    return path


def test_an_unknown_figure_format_is_refused(tmp_path):
    import matplotlib.figure
    with pytest.raises(ParameterError, match=r"no figure format '\.xyz'"):
        write_figure(matplotlib.figure.Figure(), tmp_path / "f.xyz")


def test_the_grid_ends_at_gamma_max():
    np.testing.assert_array_equal(strain_grid(0.055, 0.01),
                                  [0.01, 0.02, 0.03, 0.04, 0.05, 0.055])
    np.testing.assert_array_equal(strain_grid(-0.05, 0.01), -0.01 * np.arange(1, 6))
    assert strain_grid(0.05, 0.05).tolist() == [0.05]
    for bad in ((0.05, 0.2), (0.0, 0.01), (float("nan"), 0.01), (0.05, 0.0)):
        with pytest.raises(ParameterError):
            strain_grid(*bad)


def test_shear_writes_into_a_missing_folder(tmp_path):
    out = tmp_path / "new" / "s.csv"
    assert main(["shear", str(_data(tmp_path)), "--gamma-max", "0.015", "--dgamma", "0.01",
                 "-o", str(out), "-q"]) == 0
    assert pd.read_csv(out)["gamma"].tolist() == [0.0, 0.01, 0.015]


def test_ctrl_c_and_os_errors_are_one_line(tmp_path, capsys, monkeypatch):
    def interrupted(args):
        raise KeyboardInterrupt

    def disk_full(args):
        raise OSError(28, "No space left on device", str(args.output))

    argv = ["shear", str(_data(tmp_path)), "--gamma-max", "0.01", "-o", str(tmp_path / "s.csv")]
    for run, status, line in [(interrupted, 130, "lmpfiber shear: interrupted"),
                              (disk_full, 2, f"lmpfiber shear: error: {tmp_path / 's.csv'}: "
                                             "No space left on device")]:
        monkeypatch.setattr(shear_command, "run", run)
        capsys.readouterr()
        # the parser keeps the function registered at build time: rebuild through main
        assert main(argv) == status
        assert capsys.readouterr().err.strip() == line
