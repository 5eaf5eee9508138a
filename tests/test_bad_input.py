"""Bad input, table-driven: every case is refused with a typed error that names the parameter
or the file, before any LAMMPS instance starts (the fixture below makes starting one fail).

CLI cases assert the exit status (2, from ``main`` or argparse), one line per message and the
name in the error; API cases assert the exception type and the name. Each case builds its
files in a fresh folder from the small valid ones of :func:`files`.
"""

from __future__ import annotations

import pickle
import shlex
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lmpfiber import Box, Network
from lmpfiber.cli import main
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import DataFileError, LmpfiberError, ParameterError, SettingsMismatchError
from lmpfiber.io import read_data, write_data
from lmpfiber.jobs import SampleJob
from lmpfiber.models import dilute, generate, mikado, packing, triangular, voronoi
from lmpfiber.protocol import Protocol, preset, run_sample, strain_grid
from lmpfiber.records import Journal, read_journal, read_record, write_record


class _Crafted:
    """A pickle that would create a file when unpickled."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


@pytest.fixture(autouse=True)
def no_lammps(monkeypatch):
    """Starting LAMMPS fails the test: every case must be refused before any computing."""
    def refuse(*args, **kwargs):
        raise AssertionError("a LAMMPS instance was started")
    for module in ("lmpfiber.engines.lammps.driver", "lmpfiber.models.packing"):
        monkeypatch.setattr(sys.modules[module], "new_instance", refuse)


def _edit(lines: list[str], section: str, row: int, new: str) -> str:
    """The file with row ``row`` of ``section`` replaced (``new`` formatted with the row's
    fields)."""
    out = list(lines)
    k = out.index(section) + 2 + row
    out[k] = new.format(*out[k].split("#")[0].split())
    return "\n".join(out) + "\n"


def _data_files(tmp_path: Path) -> dict[str, Path]:
    """A valid 2D and 3D data file, and broken ones: empty, truncated, no data file, binary,
    a zero-length bond, a bond listed twice, an atom far outside the box."""
    write_data(triangular(W=8, z=3.3, seed=1), tmp_path / "net.data")
    lines = (tmp_path / "net.data").read_text().splitlines()
    grid = np.array([(i, j, k) for i in range(3) for j in range(3) for k in range(3)], float)
    pairs = [(a, b) for a in range(27) for b in range(a + 1, 27)
             if np.abs(grid[a] - grid[b]).sum() == 1]
    write_data(Network(grid + 0.5, Box((3.0, 3.0, 3.0)), pairs, np.ones(len(pairs))),
               tmp_path / "cube.data")
    first_bond = lines[lines.index("Bonds") + 2].split("#")[0].split()
    a, b = int(first_bond[2]), int(first_bond[3])
    at_a = lines[lines.index("Atoms # bond") + 1 + a].split()  # ids are the rows, from 1
    texts = {"empty": "", "truncated": "\n".join(lines[:40]) + "\n",
             "junk": "hello, this is no data file\n",
             "zero": _edit(lines, "Atoms # bond", b - 1, "{0} {1} {2} " + " ".join(at_a[3:6])),
             "duplicate": _edit(lines, "Bonds", 1, "{0} " + " ".join(first_bond[1:])
                                + " # fiber 0"),
             "outside": _edit(lines, "Atoms # bond", 0, "{0} {1} {2} 55.0 {4} {5}")}
    for name, text in texts.items():
        (tmp_path / f"{name}.data").write_text(text)
    (tmp_path / "binary.data").write_bytes(bytes(range(256)))
    return {p.stem: p for p in tmp_path.glob("*.data")}


@pytest.fixture
def files(tmp_path):
    """Valid and broken input files, an empty output folder and a plain file, by name."""
    paths = _data_files(tmp_path)
    paths.update(folder=tmp_path / "folder", a_file=tmp_path / "a_file",
                 missing=tmp_path / "missing.data", corrupt=tmp_path / "corrupt.json",
                 pickled=tmp_path / "pickled.journal", garbage=tmp_path / "garbage.journal",
                 records=tmp_path / "records")
    paths["folder"].mkdir()
    paths["a_file"].write_text("x")
    paths["corrupt"].write_text('{"table": {"file": "x.parquet"')
    paths["pickled"].write_bytes(pickle.dumps(_Crafted(tmp_path / "EXECUTED")))
    paths["garbage"].write_bytes(b"no journal at all")
    paths.update(study=tmp_path / "study.toml", typo=tmp_path / "typo.toml",
                 not_toml=tmp_path / "not.toml", damaged=tmp_path / "damaged")
    paths["study"].write_text('name = "ok"\nseeds = 1\n[[models]]\nmodel = "triangular"\n'
                              'W = 8\nz = 3.3\n')
    paths["typo"].write_text('name = "a"\nseeds = 1\nmodles = []\n')
    paths["not_toml"].write_text("name = \n")
    paths["damaged"].mkdir()
    (paths["damaged"] / "store.json").write_text("{bad")
    job = SampleJob("triangular", {"W": 8, "z": 3.3, "seed": 1},
                    protocol=preset("fast").protocol, minimizer=preset("fast").minimizer)
    meta = {"network": {"model": "triangular", "W": 8, "z": 3.3, "seed": 1},
            "protocol": asdict(job.protocol),
            "engine": {"mu": 1.0, "minimizer": asdict(job.minimizer)},
            "critical": {"+1": {}, "-1": {}}}
    table = pd.DataFrame({"gamma": [0.0, 0.1], "phase": ["initial", "sweep"]})
    paths["record"] = write_record(paths["records"] / f"{job.stem}.json", table, meta)
    return paths


SAMPLE = "sample triangular --W 8 --z 3.3 --seed 1 --preset fast"
GEN = "generate triangular --W 10 --seed 1"
SHEAR = "--gamma-max 0.05 -o {folder}/s.csv"

#: name -> (command line, with {file} names and {sample} for SAMPLE; text of the error)
CLI = {
    "seed negative": ("generate triangular --W 10 --seed -1 -o {folder}/n.data",
                      "--seed: must be a non-negative integer, got -1"),
    "W too large": ("generate triangular --W 100000 --seed 1 -o {folder}/n.data",
                    "--W: triangular W = 100000 needs about"),
    "W odd": ("generate triangular --W 7 --seed 1 -o {folder}/n.data", "--W: must be an even"),
    "W not a number": ("generate triangular --W ten --seed 1 -o {folder}/n.data",
                       "--W: invalid int"),
    "z above max": ("{gen} --z 6.5 -o {folder}/n.data",
                    "--z: target connectivity must be in (2, 5.4]"),
    "z below floor": ("{gen} --z 1.5 -o {folder}/n.data",
                      "--z: target connectivity must be in (2,"),
    "option of another model": ("{gen} --density 3 -o {folder}/n.data",
                                "--density: is an option of mikado"),
    "mikado small box": ("generate mikado --W 3 --seed 1 -o {folder}/m.data",
                         "--W: fibers must be shorter than half the box"),
    "mikado density": ("generate mikado --W 20 --seed 1 --density -1 -o {folder}/m.data",
                       "--density: must be in (0, inf)"),
    "mikado length": ("generate mikado --W 20 --seed 1 --length 15 -o {folder}/m.data",
                      "--length: fibers must be shorter"),
    "voronoi W": ("generate voronoi --W 2 --seed 1 -o {folder}/v.data",
                  "--W: must be in [4, inf)"),
    "voronoi z": ("generate voronoi --W 10 --seed 1 --z 3.5 -o {folder}/v.data",
                  "--z: target connectivity must be in (2, 3]"),
    "packing dim": ("generate packing --W 4 --seed 1 --dim 4 -o {folder}/p.data",
                    "--dim: invalid choice"),
    "packing W": ("generate packing --W 2 --seed 1 -o {folder}/p.data",
                  "--W: must be an integer >= 4"),
    "output is a folder": ("{gen} -o {folder}", "folder is a folder; name a file"),
    "output under a file": ("{gen} -o {a_file}/n.data", "a_file is a file, not a folder"),
    "dgamma above gamma-max": ("shear {net} --dgamma 0.2 " + SHEAR,
                               "--dgamma: must be in (0, 0.05]"),
    "gamma-max zero": ("shear {net} --gamma-max 0 -o {folder}/s.csv",
                       "--gamma-max: must be non-zero"),
    "2D file as 3D": ("shear {net} --dim 3 " + SHEAR, "net.data: records a 2D network"),
    "3D file as 2D": ("shear {cube} --dim 2 " + SHEAR, "cube.data: atoms have different z"),
    "3D file as 2D, critical": ("critical {cube} --dim 2", "cube.data: atoms have different z"),
    "empty data file": ("shear {empty} " + SHEAR, "empty.data: empty file"),
    "truncated data file": ("shear {truncated} " + SHEAR,
                            "truncated.data:21: Atoms section has"),
    "not a data file": ("shear {junk} " + SHEAR, "junk.data: no Atoms section"),
    "binary data file": ("shear {binary} " + SHEAR, "binary.data: not a text file"),
    "missing data file": ("shear {missing} " + SHEAR, "missing.data: cannot read"),
    "zero-length bond": ("shear {zero} " + SHEAR, "zero.data:84: bond of zero length"),
    "duplicated bond": ("shear {duplicate} " + SHEAR,
                        "duplicate.data:85: the bond of line 84 is listed again"),
    "atom outside the box": ("shear {outside} " + SHEAR, "outside.data:23: atom at (55.0"),
    "mu": ("shear {net} --mu -1 " + SHEAR, "--mu must be > 0"),
    "kappa": ("shear {net} --kappa -1 " + SHEAR, "--kappa: must be in [0, inf)"),
    "ftol": ("shear {net} --ftol 0 " + SHEAR, "--ftol must be > 0"),
    "min style": ("shear {net} --min bfgs " + SHEAR, "--min: invalid choice"),
    "csv output is a folder": ("shear {net} --gamma-max 0.05 -o {folder}",
                               "is a folder; name a file"),
    "bisections": ("critical {net} --bisections 0", "--bisections: must be an integer >= 1"),
    "threshold": ("critical {net} --threshold=-1e-9", "--threshold must be > 0"),
    "settle": ("critical {net} --settle 1.5", "--settle: must be in (0, 1)"),
    "pickled journal": ("critical {net} --journal {pickled}",
                        "pickled.journal: a journal in the pickled format"),
    "foreign journal": ("critical {net} --journal {garbage}",
                        "garbage.journal: not an lmpfiber journal"),
    "per-decade": ("{sample} --per-decade 0 -o {folder}", "--per-decade: must be an integer"),
    "sample kappa": ("{sample} --kappa -0.001 -o {folder}", "--kappa: must be in [0, inf)"),
    "bending without fibers": ("sample voronoi --W 8 --seed 1 --kappa 1e-5 -o {folder}",
                               "--kappa: bending needs fibers"),
    "network below percolation": ("sample triangular --W 10 --z 2.3 --seed 1 -o {folder}",
                                  "network: does not span its periodic box along y"),
    "records into a file": ("{sample} -o {a_file}", "a_file is a file, not a folder"),
    "record of other settings": (
        "{sample} --dgamma 0.005 --threshold 1e-7 --min cg -o {records}",
        "--output: {record} is a record of other settings (minimizer.style: recorded 'fire', "
        "asked 'cg'; protocol.dgamma: recorded 0.01, asked 0.005; protocol.threshold"),
    "missing record": ("plot {missing}.json -o {folder}/f.png",
                       "missing.data.json: not a readable"),
    "corrupt record": ("plot {corrupt} -o {folder}/f.png",
                       "corrupt.json: not a readable lmpfiber record"),
    "figure suffix": ("plot {record} -o {folder}/f.xyz", "f.xyz must end in .png"),
    "draw suffix": ("draw {net} -o {folder}/f.docx", "f.docx must end in .png"),
    "movie suffix": ("movie {record} -o {folder}/m.avi", "m.avi must end in .mp4, .gif"),
    "report source": ("report {missing} -o {folder}/r", "no such file or folder"),
    "report of an empty store": ("report {damaged} -o {folder}/r",
                                 "source: {damaged} holds no finished record"),
    "study setting": ("study plan {typo}", "typo.toml: modles: is not a study setting"),
    "study not TOML": ("study plan {not_toml}", "not.toml is not valid TOML"),
    "study workers": ("study run {study} --workers 0 -o {folder}/s", "--workers must be > 0"),
    "study threads": ("study run {study} --threads-per-worker 0 -o {folder}/s",
                      "--threads-per-worker must be > 0"),
    "store is a file": ("study run {study} -o {a_file}", "store: {a_file} is a file"),
    "not a store": ("study status {folder}", "{folder}: not a study store (no store.json"),
    "damaged store": ("study status {damaged}",
                      "damaged/store.json: not a readable study store file"),
    "table of nothing": ("study table {missing} -o {folder}/t.parquet",
                         "missing.data: no such record or folder"),
    "calibrate a non-store": ("study calibrate {folder} -o {folder}/c.csv",
                              "not a study store"),
}


@pytest.mark.parametrize("case", sorted(CLI))
def test_cli_refuses_bad_input_in_one_line(case, files, capsys):
    command, expected = CLI[case]
    names = {k: str(v) for k, v in files.items()}
    argv = shlex.split(command.format(sample=SAMPLE, gen=GEN, **names))
    try:
        status = main(argv)
    except SystemExit as exc:  # refused by argparse while reading the command line
        status = exc.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    # the error, after any warning, each on one line: no traceback
    assert all(line.startswith("lmpfiber") for line in lines) and "error" in lines[-1]
    assert expected.format(**names) in lines[-1]
    assert not any(files["folder"].iterdir())  # nothing written
    assert not (files["pickled"].parent / "EXECUTED").exists()  # nothing unpickled


def _reference():
    return ReferenceShear(triangular(W=8, z=3.3, seed=1))


def _two_journals(f):
    Journal(f["records"] / "j", {"a": 1})
    Journal(f["records"] / "j", {"a": 2})


#: name -> (call of the files, exception type, text of its message)
API = {
    "write_data arguments swapped": (lambda f: write_data("f.data", triangular(W=8, seed=1)),
                                     ParameterError,
                                     "network: must be a Network, got str 'f.data'"),
    "LammpsShear of a path": (lambda f: LammpsShear("net.data"), ParameterError,
                              "network: must be a Network, got str 'net.data'"),
    "ReferenceShear of a path": (lambda f: ReferenceShear("net.data"), ParameterError,
                                 "network: must be a Network"),
    "seed None": (lambda f: generate("triangular", W=10, seed=None), ParameterError,
                  "seed: must be a non-negative integer (None would give an irreproducible"),
    "seed float": (lambda f: triangular(W=10, seed=1.5), ParameterError,
                   "seed: must be a non-negative integer, got 1.5"),
    "seed bool": (lambda f: voronoi(W=10, seed=True), ParameterError,
                  "seed: must be a non-negative integer, got True"),
    "unknown keyword": (lambda f: generate("triangular", W=10, seed=1, density=3),
                        ParameterError, "density: is no keyword of model 'triangular'"),
    "missing seed": (lambda f: generate("triangular", W=10), ParameterError,
                     "seed: model 'triangular' needs the keyword 'seed'"),
    "W infinite": (lambda f: mikado(W=float("inf"), seed=1), ParameterError,
                   "W: must be in (0, inf)"),
    "W NaN": (lambda f: voronoi(W=float("nan"), seed=1), ParameterError,
              "W: must be in [4, inf)"),
    "packing dim": (lambda f: packing(W=4, seed=1, dim=4), ParameterError,
                    "dim: must be 2 or 3"),
    "dilution z": (lambda f: dilute(triangular(W=8, seed=1), z=7.0,
                                    rng=np.random.default_rng(0)),
                   ParameterError, "z: target connectivity must be in (2,"),
    "protocol dgamma": (lambda f: Protocol(dgamma=-1), ParameterError,
                        "dgamma: must be in (0, inf)"),
    "protocol bisections": (lambda f: Protocol(bisections=0), ParameterError,
                            "bisections: must be an integer >= 1, got 0"),
    "protocol threshold NaN": (lambda f: Protocol(threshold=float("nan")), ParameterError,
                               "threshold: must be in (0, inf), got nan"),
    "minimizer ftol": (lambda f: Minimizer(ftol=0.0), ParameterError,
                       "ftol: must be in (0, inf)"),
    "minimizer style": (lambda f: Minimizer(style="bfgs"), ParameterError,
                        "style: unknown minimizer"),
    "job model": (lambda f: SampleJob("hexagonal", {"W": 8, "seed": 1}), ParameterError,
                  "model: unknown model 'hexagonal'"),
    "job seed": (lambda f: SampleJob("triangular", {"W": 8}), ParameterError,
                 "seed: a sample needs"),
    "job kappa": (lambda f: SampleJob("triangular", {"W": 8, "seed": 1}, kappa=-1.0),
                  ParameterError, "kappa: must be in [0, inf)"),
    "strain grid": (lambda f: strain_grid(0.05, 0.2), ParameterError,
                    "dgamma: must be in (0, 0.05]"),
    "read_data dim": (lambda f: read_data(f["net"], dim=4), ParameterError,
                      "dim: must be 2, 3"),
    "run_sample of a path": (lambda f: run_sample("net.data"), ParameterError,
                             "engine: must be a shear engine (LammpsShear or ReferenceShear), "
                             "got str"),
    "run_sample protocol name": (lambda f: run_sample(_reference(), "paper"), ParameterError,
                                 "protocol: must be a Protocol, got str 'paper'"),
    "reference mu": (lambda f: ReferenceShear(triangular(W=8, seed=1), mu=0.0),
                     ParameterError, "mu: must be in (0, inf)"),
    "box length": (lambda f: Box((1.0, -1.0)), ParameterError, "box.lengths"),
    "self bond": (lambda f: Network([[0.0, 0.0], [1.0, 0.0]], Box((4.0, 4.0)), [(0, 0)],
                                    [1.0]),
                  ParameterError, "bonds: a bond cannot join a node to itself"),
    "corrupt record": (lambda f: read_record(f["corrupt"]), DataFileError,
                       "corrupt.json: not a readable lmpfiber record"),
    "pickled journal": (lambda f: read_journal(f["pickled"]), DataFileError,
                        "pickled.journal: a journal in the pickled format"),
    "journal of another run": (_two_journals, SettingsMismatchError,
                               "records/j belongs to another run"),
    "record of other settings": (
        lambda f: SampleJob("triangular", {"W": 8, "z": 3.3, "seed": 1}).write(f["records"]),
        SettingsMismatchError, "is a record of other settings"),
    "data file 2D as 3D": (lambda f: read_data(f["net"], dim=3), DataFileError,
                           "net.data: records a 2D network"),
}


@pytest.mark.parametrize("case", sorted(API))
def test_api_refuses_bad_input_by_name(case, files):
    call, kind, expected = API[case]
    with pytest.raises(kind) as info:
        call(files)
    assert isinstance(info.value, (LmpfiberError, ValueError))
    assert expected in str(info.value)
    assert not (files["pickled"].parent / "EXECUTED").exists()


def test_enough_cases():
    assert len(CLI) >= 40 and len(CLI) + len(API) >= 80
