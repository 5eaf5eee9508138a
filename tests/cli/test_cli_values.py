"""Command-line options reach the engine: checked by the values they change, not by the
columns they leave (--mu scales sigma, K and K_c; --dim picks the shear plane; --min and
--ftol show in the record's stop reasons and tolerances; the direction labels of a record
with asymmetric gamma_c)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from lmpfiber.cli import main
from lmpfiber.records import read_record

FAST = ["--dgamma", "0.05", "--bisections", "10", "--excess-min", "1e-4"]
G_TRIANGULAR = np.sqrt(3) / 4  # shear modulus of the full triangular lattice / mu


@pytest.fixture(scope="module")
def files(tmp_path_factory, diluted_data):
    """Data files: the full lattice W = 8 (affine, sigma_xy = sqrt3/4 mu gamma), the same
    without lmpfiber's dimension comment and with z bounds of 8 (a planar file of another
    tool), a diluted lattice and a 3D packing."""
    folder = tmp_path_factory.mktemp("data")
    paths = {name: folder / f"{name}.data" for name in ("full", "packing3d")}
    paths["diluted"] = diluted_data
    assert main(["generate", "triangular", "--W", "8", "--seed", "0", "--no-cut",
                 "-o", str(paths["full"])]) == 0
    assert main(["generate", "packing", "--W", "4", "--seed", "1", "--dim", "3",
                 "-o", str(paths["packing3d"])]) == 0
    lines = paths["full"].read_text().splitlines(keepends=True)
    paths["foreign"] = folder / "foreign.data"
    paths["foreign"].write_text("".join(x for x in lines if "lmpfiber dimension" not in x)
                                .replace("-0.5 0.5 zlo zhi", "-4.0 4.0 zlo zhi"))
    return paths


def shear(data, tmp_path, *extra: str, gamma_max: str = "0.02", dgamma: str = "0.01"):
    out = tmp_path / f"shear{len(list(tmp_path.iterdir()))}.csv"
    assert main(["shear", str(data), "--gamma-max", gamma_max, "--dgamma", dgamma, *extra,
                 "-q", "-o", str(out)]) == 0
    return pd.read_csv(out)


# -- shear: --mu and --dim ----------------------------------------------------------------------
def test_shear_mu_scales_the_full_lattice_modulus(files, tmp_path):
    for mu in (1.0, 2.0):
        t = shear(files["full"], tmp_path, "--mu", str(mu))
        # K = G + O(gamma): 3e-5 below G over the first step of 0.01
        assert t["K"].iloc[0] == pytest.approx(mu * G_TRIANGULAR, rel=1e-4)
        assert t["sigma_xy"].iloc[1] == pytest.approx(mu * G_TRIANGULAR * 0.01, rel=1e-4)


def test_shear_mu_doubles_energy_stress_and_K_after_relaxation(files, tmp_path):
    one, two = (shear(files["diluted"], tmp_path, "--mu", mu, gamma_max="0.4", dgamma="0.1")
                for mu in ("1", "2"))
    assert one["converged"].all() and two["converged"].all()
    rigid = one["sigma_xy"].abs() > 1e-6
    assert rigid.sum() == 2 and (~rigid).sum() == 3  # gamma_c ~ 0.28
    for col in ("energy", "sigma_xy", "sigma_xx", "sigma_yy", "K"):
        np.testing.assert_allclose(two[col][rigid], 2 * one[col][rigid], rtol=1e-7)
    np.testing.assert_allclose(two["sigma_xy"][~rigid], 0.0, atol=1e-11)


def test_shear_dim_inferred_and_overridden(files, tmp_path):
    # the planar file of another tool is 2D by default: sheared in xy, the lattice resists
    planar = shear(files["foreign"], tmp_path)
    assert planar["sigma_xy"].iloc[1] == pytest.approx(G_TRIANGULAR * 0.01, rel=1e-4)
    # --dim 3: the same nodes in a 3D box (8 thick) sheared in xz; all at z = 0, so nothing
    # deforms
    flat3d = shear(files["foreign"], tmp_path, "--dim", "3")
    np.testing.assert_allclose(flat3d[["K", "sigma_xy", "sigma_xz"]], 0.0, atol=1e-12)
    assert flat3d["energy"].max() < 1e-20
    # a 3D data file is 3D without --dim: the xz shear loads it (sigma_xz, K = d sigma_xz/dgamma)
    packed = shear(files["packing3d"], tmp_path, gamma_max="0.1", dgamma="0.05")
    assert (packed["sigma_xz"].iloc[1:] > 1e-4).all()
    np.testing.assert_allclose(packed["K"].iloc[-1], np.gradient(
        packed["sigma_xz"], packed["gamma"], edge_order=1)[-1], rtol=1e-12)
    assert (packed["sigma_xz"].abs() > 10 * packed["sigma_xy"].abs()).iloc[1:].all()


# -- critical: --mu -----------------------------------------------------------------------------
def test_critical_mu_doubles_K_c_at_the_same_gamma_c(files, capsys):
    found = {}
    for mu in ("1", "2"):
        capsys.readouterr()
        assert main(["critical", str(files["diluted"]), *FAST, "--mu", mu, "-q"]) == 0
        found[mu] = json.loads(capsys.readouterr().out)
    assert found["2"]["gamma_c"] == pytest.approx(found["1"]["gamma_c"],
                                                  abs=found["1"]["width"])
    assert found["2"]["K_c"] == pytest.approx(2 * found["1"]["K_c"], rel=2e-3)


# -- sample: --mu, --min, --ftol and the direction labels ----------------------------------------
@pytest.fixture(scope="module")
def records(tmp_path_factory, sample_args, sample_stem, default_sample):
    """The shared sample (tests/cli/conftest.py) with the defaults, and with
    --mu 2 --min cg --ftol 1e-10."""
    folder = tmp_path_factory.mktemp("options")
    assert main(sample_args + ["--mu", "2", "--min", "cg", "--ftol", "1e-10",
                               "-o", str(folder)]) == 0
    return default_sample, read_record(folder / f"{sample_stem}.json")


def test_sample_direction_labels_match_the_table(records):
    """gamma_c is asymmetric (0.2809 / -0.2962), so a swapped label or sign shows."""
    meta, table = records[0].metadata, records[0].table
    plus, minus = meta["critical"]["+1"], meta["critical"]["-1"]
    assert plus["gamma_c"] > 0 > minus["gamma_c"]
    assert abs(minus["gamma_c"]) - plus["gamma_c"] > 100 * plus["width"]
    for label, d in (("+1", 1), ("-1", -1)):
        c = meta["critical"][label]
        assert c["direction"] == d
        sweep = table[(table["direction"] == d) & (table["phase"] == "sweep")]
        assert (sweep["gamma_c"] == c["gamma_c"]).all()
        assert c["gamma_lo"] == pytest.approx(c["gamma_c"] - d * c["width"] / 2, rel=1e-12)
        assert sweep["K"].iloc[0] == c["K_c"]  # K_c: the first two sweep points
        assert (d * sweep["sigma_xy"] > 0).all()
        assert meta["force_histogram_at_gamma_c"][label]["density"]
    assert meta["K_c_mean"] == pytest.approx((plus["K_c"] + minus["K_c"]) / 2, rel=1e-15)
    assert plus["K_c"] != pytest.approx(minus["K_c"], rel=0.1)


def test_sample_mu_doubles_stress_and_K_c(records):
    default, options = records
    assert (default.metadata["engine"]["mu"], options.metadata["engine"]["mu"]) == (1.0, 2.0)
    for label in ("+1", "-1"):
        one, two = default.metadata["critical"][label], options.metadata["critical"][label]
        assert two["gamma_c"] == pytest.approx(one["gamma_c"], abs=one["width"])
        assert two["K_c"] == pytest.approx(2 * one["K_c"], rel=2e-3)
    assert options.metadata["K_c_mean"] == pytest.approx(2 * default.metadata["K_c_mean"],
                                                         rel=2e-3)
    a, b = (r.table[r.table["phase"] == "sweep"] for r in records)
    np.testing.assert_allclose(b["sigma_xy"], 2 * a["sigma_xy"].to_numpy(), rtol=2e-3)


def test_sample_min_and_ftol_reach_the_engine(records):
    default, options = records
    for rec, style, ftol in ((default, "fire", 1e-12), (options, "cg", 1e-10)):
        engine = rec.metadata["engine"]
        assert engine["minimizer"]["style"] == style
        assert engine["ftol"] == ftol  # the tolerance the engine relaxed to
        stops = rec.table["stop"]
        assert stops.str.startswith(f"{style} to ").all()
        assert not stops.str.contains("cg" if style == "fire" else "fire").any()
        unsettled = rec.table[~rec.table["settled"]]
        assert (unsettled["fnorm"] <= ftol).all()
    assert options.metadata["engine"]["minimizer"]["ftol"] == 1e-10
    assert default.metadata["engine"]["minimizer"]["ftol"] is None
    # a tolerance 100 x looser leaves some states between the two
    assert (options.table["fnorm"] > 1e-12).sum() >= 3
    # conjugate gradients evaluate forces about twice per iteration (line search), FIRE once
    for rec, lo, hi in ((default, 1.0, 1.2), (options, 1.8, 2.2)):
        busy = rec.table[rec.table["iterations"] > 50]
        ratio = busy["evaluations"] / busy["iterations"]
        assert lo <= ratio.median() <= hi
