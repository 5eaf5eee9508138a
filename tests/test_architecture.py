"""The shape of the package: import directions, room sizes, private names, where it imports."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "lmpfiber"
#: Largest function and module, in lines.
MAX_FUNCTION, MAX_MODULE = 60, 400


def _lint_imports(cwd: Path, pythonpath: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` with the project's contracts on the ``lmpfiber`` found first on
    ``pythonpath``."""
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    exe = Path(sys.executable).with_name("lint-imports")
    return subprocess.run([str(exe), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_import_contracts_are_kept():
    run = _lint_imports(ROOT, ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "4 kept, 0 broken" in run.stdout


def test_import_contracts_catch_an_upward_import(tmp_path):
    """A module of the reference engine that imports a production solver breaks the
    reference's contract (and the layers': engines may not import above them)."""
    copy = tmp_path / "lmpfiber"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "engines" / "reference" / "shortcut.py").write_text(
        "from ...solvers import newton_polish\n")
    (copy / "physics" / "upward.py").write_text("from ..protocol import Protocol\n")
    run = _lint_imports(tmp_path, tmp_path)
    assert run.returncode != 0
    assert "lmpfiber.engines.reference.shortcut -> lmpfiber.solvers" in run.stdout
    assert "lmpfiber.physics.upward -> lmpfiber.protocol" in run.stdout
    assert "2 kept, 2 broken" in run.stdout


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_rooms_are_small(path):
    """No module over 400 lines, no function over 60."""
    source = path.read_text()
    assert source.count("\n") <= MAX_MODULE
    long = [f"{node.name}: {node.end_lineno - node.lineno + 1} lines"
            for node in ast.walk(ast.parse(source))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION]
    assert not long


def test_no_test_imports_a_private_name():
    found = []
    for path in sorted((ROOT / "tests").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("lmpfiber"):
                found += [f"{path.name}: {node.module}.{a.name}" for a in node.names
                          if a.name.startswith("_") and not a.name.startswith("__")]
    assert not found


def test_import_from_the_repository_root():
    """``import lmpfiber`` where a user stands in the clone (the source folder shadows an
    installed package): the decks are found and the digest taken."""
    code = ("import lmpfiber, lmpfiber.paths; "
            "print(lmpfiber.paths.template_dir() / 'shear.lmp', lmpfiber.code_digest())")
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    deck, digest = run.stdout.split()
    assert Path(deck).is_file() and len(digest) == 12


def test_analysis_imports_without_lammps():
    """lmpfiber.analysis and everything it imports load with the lammps module unavailable."""
    code = ("import sys; sys.modules['lammps'] = None; import pkgutil, importlib, "
            "lmpfiber.analysis as a; "
            "[importlib.import_module(m.name) for m in pkgutil.walk_packages(a.__path__, "
            "'lmpfiber.analysis.')]; print('lammps' in sys.modules and sys.modules['lammps'])")
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "None"


def test_only_lmpfiber_is_installed():
    """The distribution installs no top-level name but ``lmpfiber`` (no bare ``analysis``)."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = config["packages"]
    assert all(p == "lmpfiber" or p.startswith("lmpfiber.") for p in packages)
    found = {".".join(d.relative_to(ROOT).parts) for d in PACKAGE.rglob("*")
             if (d / "__init__.py").is_file()}
    assert found | {"lmpfiber", "lmpfiber.templates"} == set(packages)
