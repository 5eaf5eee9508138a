"""Command line of the protocol: critical, sample (resumable, also with bending), plot, and
one-line errors."""

from __future__ import annotations

import json
from importlib import metadata

import numpy as np
import pytest

from lmpfiber.cli import main
from lmpfiber.physics.shear import differential_modulus
from lmpfiber.provenance import code_digest
from lmpfiber.records import read_record, write_record

FAST = ["--dgamma", "0.05", "--bisections", "10", "--excess-min", "1e-4"]
SWEEP = ["--excess-max", "1e-1", "--per-decade", "1"]


def exit_code(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.fixture(scope="module")
def data(diluted_data):
    """triangular W = 8, z = 3.3, seed 5 (tests/cli/conftest.py)."""
    return diluted_data


def test_critical_prints_one_json_object(data, capsys):
    capsys.readouterr()
    assert main(["critical", str(data), *FAST, "--min", "fire"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("gamma_c", "gamma_lo", "gamma_hi", "K_c", "width", "minimizations",
                "iterations"):
        assert key in out
    assert out["gamma_lo"] < out["gamma_c"] < out["gamma_hi"]
    assert out["width"] == pytest.approx(0.05 / 2 ** 10)
    assert main(["critical", str(data), *FAST, "--negative"]) == 0
    neg = json.loads(capsys.readouterr().out)
    assert neg["direction"] == -1 and neg["gamma_c"] < 0
    # settled rigidity is the command-line default; 'off' converges every trial
    assert main(["critical", str(data), *FAST, "--min", "fire", "--settle", "off"]) == 0
    full = json.loads(capsys.readouterr().out)
    assert full["gamma_c"] == pytest.approx(out["gamma_c"], rel=1e-6)


def test_critical_journal_replays_a_finished_run(data, tmp_path, capsys):
    journal = tmp_path / "c.journal"
    argv = ["critical", str(data), *FAST, "--journal", str(journal)]
    capsys.readouterr()
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    size = journal.stat().st_size
    assert main(argv) == 0  # every state replayed from the journal, none relaxed again
    again = json.loads(capsys.readouterr().out)
    assert again["gamma_c"] == first["gamma_c"] and again["K_c"] == first["K_c"]
    assert again["iterations"] == first["iterations"] and journal.stat().st_size == size
    assert main(argv[:-2] + ["--bisections", "9", "--journal", str(journal)]) == 2
    assert "journal:" in capsys.readouterr().err


def test_sample_writes_record_skips_it_and_plots(tmp_path, capsys, saved_figures):
    argv = ["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "5", *FAST, *SWEEP,
            "-q", "-o", str(tmp_path / "runs")]
    assert main(argv) == 0
    path = tmp_path / "runs" / "triangular_W8_z3.3_seed5.json"
    assert not path.with_suffix(".journal").exists()  # the journal goes once recorded
    rec = read_record(path)
    meta = rec.metadata
    assert meta["network"]["seed"] == 5 and meta["network"]["W"] == 8
    assert meta["protocol"]["bisections"] == 10 and meta["engine"]["name"] == "lammps"
    assert meta["engine"]["lammps_version"] > 20200000 and meta["versions"]["lmpfiber"]
    assert set(meta["critical"]) == {"+1", "-1"}
    assert meta["wall_time"]["total"] >= meta["wall_time"]["bisection"] > 0
    assert meta["cpu_time"]["total"] >= meta["cpu_time"]["bisection"] > 0
    assert meta["cpu_time"]["total"] == pytest.approx(rec.table["cpu_seconds"].sum())
    assert meta["versions"]["lmpfiber_code"] == code_digest()
    assert (meta["versions"]["qdldl"], meta["versions"]["scipy"]) == (
        metadata.version("qdldl"), metadata.version("scipy"))
    assert (rec.table["code"] == code_digest()).all()
    sweep = rec.table[rec.table["phase"] == "sweep"]
    assert sorted(sweep["direction"].unique()) == [-1, 1] and len(sweep) == 2 * 4
    assert sweep["rigid"].all()
    stamp = path.stat().st_mtime_ns
    capsys.readouterr()
    assert main(argv) == 0                                     # resumable: skipped
    assert "skipped" in capsys.readouterr().err and path.stat().st_mtime_ns == stamp
    assert main(argv + ["--force", "--bisections", "8"]) == 0
    assert read_record(path).metadata["protocol"]["bisections"] == 8
    png = tmp_path / "fig.png"
    assert main(["plot", str(path), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (fig,) = saved_figures  # the plotted data: this record's sweeps and gamma_c
    left, right = fig.axes[:2]
    table = read_record(path).table
    for n, d in enumerate((1, -1)):
        rows = table[(table["direction"] == d) & (table["phase"] == "sweep")]
        energy, sigma, modulus = left.lines[3 * n: 3 * n + 3]
        np.testing.assert_array_equal(energy.get_xdata(), rows["excess"])
        np.testing.assert_array_equal(energy.get_ydata(), rows["energy"].abs())
        np.testing.assert_array_equal(sigma.get_ydata(), rows["sigma_xy"].abs())
        np.testing.assert_array_equal(modulus.get_ydata(), rows["K"].abs())
        gamma_c = read_record(path).metadata["critical"][f"{d:+d}"]["gamma_c"]
        np.testing.assert_array_equal(right.lines[2 * n + 1].get_xdata(), [abs(gamma_c)] * 2)


def test_bending_sample_record_and_figure(tmp_path, capsys, saved_figures):
    argv = ["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "5", *FAST, *SWEEP,
            "-q", "-o", str(tmp_path)]
    assert main(argv) == 0 and main(argv + ["--kappa", "1e-4"]) == 0
    central = read_record(tmp_path / "triangular_W8_z3.3_seed5.json")
    path = tmp_path / "triangular_W8_z3.3_seed5_kappa0.0001.json"
    rec = read_record(path)
    meta = rec.metadata
    assert central.kappa == 0 and rec.kappa == 1e-4
    assert meta["bending"] == {"kappa": 1e-4, "kappa_reduced": 1e-4, "l0": 1.0}
    assert meta["network"] == central.metadata["network"]
    for d in ("+1", "-1"):  # the gamma_c of the central-force sample, bit for bit
        assert meta["critical"][d]["gamma_c"] == central.metadata["critical"][d]["gamma_c"]
    assert meta["engine"]["minimizer"]["polish"] == "newton"
    assert meta["engine"]["ftol"] == 1e-12 and meta["engine"]["minimizer"]["ftol"] is None
    assert meta["engine"]["bending_minimizer"]["polish"] == "fire"
    t = rec.table
    assert t["converged"].all() and list(t["phase"]).count("initial") == 1
    for d in (1, -1):
        for phase, sign in (("below", -1), ("above", 1)):
            rows = t[(t["direction"] == d) & (t["phase"] == phase)]
            assert len(rows) == 4 and (np.sign(rows["excess"]) == sign).all()
            assert (np.diff(rows["excess"]) > 0).all() and (d * rows["sigma_xy"] > 0).all()
            np.testing.assert_array_equal(  # K from this side alone
                rows["K"], differential_modulus(rows["gamma"], rows["sigma_xy"]))
    capsys.readouterr()
    assert main(argv + ["--kappa", "1e-4"]) == 0
    assert "skipped" in capsys.readouterr().err
    png = tmp_path / "a13a.png"
    assert main(["plot", str(path), str(tmp_path / "triangular_W8_z3.3_seed5.json"),
                 "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (fig,) = saved_figures  # K of the bending record on both sides, the central one above
    below, above = fig.axes[:2]
    assert len(below.lines) == 2 and len(above.lines) == 4
    for d, line in zip((1, -1), below.lines):
        rows = t[(t["direction"] == d) & (t["phase"] == "below")]
        np.testing.assert_array_equal(line.get_xdata(), rows["excess"].abs()[::-1])
        np.testing.assert_array_equal(line.get_ydata(), rows["K"].where(rows["K"] > 0)[::-1])
    sweep = central.table[(central.table["direction"] == 1) & (central.table["phase"] == "sweep")]
    np.testing.assert_array_equal(above.lines[0].get_ydata(), sweep["K"])
    assert above.lines[0].get_color() == "black"
    other = tmp_path / "other.json"
    write_record(other, t, {**meta, "network": {**meta["network"], "seed": 6}})
    capsys.readouterr()
    assert exit_code(["plot", str(path), str(other), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "records: must all be of one network" in err


@pytest.mark.parametrize("argv, name", [
    (["critical", "{data}", "--bisections", "0"], "bisections"),
    (["critical", "{data}", "--threshold", "-1e-9"], "--threshold"),
    (["critical", "{data}", "--settle", "1.5"], "settle: must be in (0, 1)"),
    (["critical", "{data}", "--settle", "fast"], "--settle must be a number or 'off'"),
    (["critical", "{data}", "--dgamma", "0.5", "--gamma-max", "0.1"],
     "--gamma-max: must be in [0.5, inf)"),
    (["critical", "{missing}"], "missing.data"),
    (["sample", "triangular", "--W", "7", "--z", "3.3", "--seed", "1", "-o", "{out}"], "W"),
    (["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "1", "--per-decade", "0",
      "-o", "{out}"], "--per-decade: must be an integer >= 1"),
    (["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "1", "--bisections", "2",
      "--excess-min", "1e-3", "-o", "{out}"], "--excess-min: must exceed"),
    (["sample", "triangular", "--W", "8", "--seed", "1", "--density", "7", "-o", "{out}"],
     "--density"),
    (["plot", "{missing}.json", "-o", "{out}.png"], "missing.data.json"),
    (["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "1", "--kappa", "-0.001",
      "-o", "{out}"], "--kappa: must be in [0, inf)"),
    (["sample", "voronoi", "--W", "8", "--seed", "1", "--kappa", "1e-5", "-o", "{out}"],
     "kappa: bending needs fibers"),
    (["sample", "packing", "--W", "8", "--seed", "1", "--kappa", "1e-5", "-o", "{out}"],
     "kappa: bending needs fibers"),
])
def test_bad_input_is_one_line_error(argv, name, data, tmp_path, capsys):
    capsys.readouterr()
    argv = [a.format(data=data, missing=tmp_path / "missing.data", out=tmp_path / "out")
            for a in argv]
    assert exit_code(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and name in err and "error" in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "out.png").exists()
