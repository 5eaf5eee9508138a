"""The study file: expansion into statepoints and seeds, normalisation, ids, errors."""

from __future__ import annotations

import hashlib

import pytest
from study_files import TINY, study_text, write_study

from lmpfiber.errors import ParameterError
from lmpfiber.protocol import preset
from lmpfiber.studies import Statepoint, load_study, parse_seeds, study_from_dict


def test_seeds_count_list_and_range():
    assert parse_seeds(3, "seeds") == (1, 2, 3)
    assert parse_seeds([5, 0, 2], "seeds") == (5, 0, 2)
    assert parse_seeds({"start": 10, "count": 2}, "seeds") == (10, 11)
    for bad, match in ((0, "seeds: must be an integer >= 1"), ([1, 1], "distinct"),
                       ([-1], r"seeds\[0\]: must be an integer >= 0"),
                       ({"stop": 3}, "start = S, count = N"), (2.5, "integer")):
        with pytest.raises(ParameterError, match=match):
            parse_seeds(bad, "seeds")


def test_lists_expand_as_a_product_with_seeds_per_table(tmp_path):
    path = write_study(tmp_path, "grid", [
        {"model": "triangular", "W": [8, 10], "z": [3.2, 3.4]},
        {"model": "triangular", "W": 12, "z": 3.3, "phantom": True, "seeds": [7]}], seeds=2)
    study = load_study(path)
    assert [(sp.W, sp.z, dict(sp.options)) for sp in study.statepoints] == [
        (8, 3.2, {}), (8, 3.4, {}), (10, 3.2, {}), (10, 3.4, {}), (12, 3.3, {"phantom": True})]
    assert [seeds for _, seeds in study.samples] == [(1, 2)] * 4 + [(7,)]
    assert study.n_samples == 9 and len(study.tasks()) == 9
    assert study.statepoints[0].protocol == TINY and study.statepoints[0].preset == "fast"


def test_defaults_given_explicitly_name_the_same_statepoint(tmp_path):
    """phantom = false (the generator's default) and bisections = 12 (the fast preset's)
    are dropped: the statepoint and its id are those of the file without them."""
    bare = study_from_dict({"name": "a", "preset": "fast", "seeds": 1,
                            "models": [{"model": "triangular", "W": 8, "z": 3.3}]})
    explicit = study_from_dict({"name": "a", "preset": "fast", "seeds": 1,
                                "protocol": {"bisections": 12}, "minimizer": {"ladder": {
                                    "first_cap": 20}},
                                "models": [{"model": "triangular", "W": 8.0, "z": 3.3,
                                            "phantom": False}]})
    assert explicit.statepoints == bare.statepoints
    assert explicit.statepoints[0].id == bare.statepoints[0].id


def test_statepoint_id_is_pinned():
    """The id hashes the canonical JSON of the statepoint: a change of the hashing (or of
    the statepoint's fields) would orphan every existing store."""
    sp = Statepoint("triangular", 20, 3.3, {}, 0.0, 1.0, "paper", {}, {}, (1, -1))
    assert sp.as_dict() == {"model": "triangular", "W": 20, "z": 3.3, "options": {},
                            "kappa": 0.0, "mu": 1.0, "preset": "paper", "protocol": {},
                            "minimizer": {}, "directions": [1, -1]}
    canonical = ('{"W":20,"directions":[1,-1],"kappa":0.0,"minimizer":{},"model":"triangular",'
                 '"mu":1.0,"options":{},"preset":"paper","protocol":{},"z":3.3}')
    assert sp.id == hashlib.sha256(canonical.encode()).hexdigest()[:16] == "b10d9d2ecfdf461a"
    assert Statepoint.from_dict(sp.as_dict()) == sp
    other = Statepoint("triangular", 20, 3.3, {}, 0.0, 1.0, "paper", {"bisections": 19}, {},
                       (1, -1))
    assert other.id != sp.id


def test_job_of_a_seed_resolves_preset_and_overrides():
    sp = Statepoint("triangular", 8, 3.3, {"phantom": True}, 0.0, 1.0, "fast", TINY,
                    {"ftol": 1e-11, "ladder": {"first_cap": 30}}, (1,))
    job = sp.job(4)
    assert job.params == {"z": 3.3, "W": 8, "seed": 4, "phantom": True}
    assert job.protocol.bisections == 6 and job.protocol.per_decade == 2
    assert job.protocol.threshold == preset("fast").protocol.threshold
    assert job.minimizer.ftol == 1e-11 and job.minimizer.ladder.first_cap == 30
    assert job.minimizer.ladder.max_cap == preset("fast").minimizer.ladder.max_cap
    assert job.directions == (1,) and job.stem == "triangular_W8_z3.3_seed4_phantomTrue"
    assert sp.settings()["protocol"]["bisections"] == 6


@pytest.mark.parametrize("data, match", [
    ({"name": "a", "seeds": 1, "modles": []}, "modles: is not a study setting"),
    ({"name": "a b", "seeds": 1, "models": [{"model": "triangular", "W": 8}]},
     "name: must be a folder name"),
    ({"name": "a", "seeds": 1, "preset": "slow", "models": [{"model": "triangular", "W": 8}]},
     "unknown preset 'slow'"),
    ({"name": "a", "seeds": 1, "directions": [1, 1], "models": [
        {"model": "triangular", "W": 8}]}, "directions: must be"),
    ({"name": "a", "seeds": 1, "protocol": {"bisection": 3}, "models": [
        {"model": "triangular", "W": 8}]}, "protocol.bisection: is not a protocol setting"),
    ({"name": "a", "seeds": 1, "protocol": {"bisections": 0}, "models": [
        {"model": "triangular", "W": 8}]}, "bisections: must be an integer >= 1"),
    ({"name": "a", "seeds": 1, "minimizer": {"ladder": {"cap": 3}}, "models": [
        {"model": "triangular", "W": 8}]}, "minimizer.ladder.cap: is not a setting"),
    ({"name": "a", "seeds": 1, "models": []}, "at least one"),
    ({"name": "a", "seeds": 1, "models": [{"model": "square", "W": 8}]}, "unknown model"),
    ({"name": "a", "seeds": 1, "models": [{"model": "triangular"}]}, "needs model"),
    ({"name": "a", "seeds": 1, "models": [{"model": "triangular", "W": 8, "density": 7}]},
     r"models\[0\].density: is not an option of triangular; its options: cut, phantom"),
    ({"name": "a", "seeds": 1, "models": [{"model": "triangular", "W": 8, "phantom": 1}]},
     "phantom: must be true or false"),
    ({"name": "a", "seeds": 1, "models": [{"model": "packing", "W": 8, "dim": 4}]},
     "unknown dim 4"),
    ({"name": "a", "seeds": 1, "models": [{"model": "triangular", "W": -8}]},
     r"models\[0\].W: must be in \(0"),
    ({"name": "a", "seeds": 1, "models": [{"model": "triangular", "W": 8, "kappa": -1}]},
     r"kappa: must be in \[0"),
    ({"name": "a", "models": [{"model": "triangular", "W": 8}]}, "give seeds"),
])
def test_bad_study_files_are_refused_naming_the_setting(data, match):
    with pytest.raises(ParameterError, match=match):
        study_from_dict(data, "s.toml")


def test_unreadable_study_file(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_study(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("name = \n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_study(tmp_path / "bad.toml")


def test_none_stands_for_an_undiluted_network():
    text = study_text("u", [{"model": "triangular", "W": 8, "z": "none"}], seeds=1)
    assert "z = \"none\"" in text
    study = study_from_dict({"name": "u", "seeds": 1, "models": [
        {"model": "triangular", "W": 8, "z": "none"}]})
    assert study.statepoints[0].z is None
    assert study.statepoints[0].job(1).stem == "triangular_W8_zfull_seed1"
