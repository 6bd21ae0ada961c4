"""Every third-party import is declared in the dependency list its module may use, every
declared dependency is used, and a command whose extra is missing says which one in one line.

The check itself is :mod:`tests.depcheck`; here it runs on the project, and on copies of the
project with a deliberate mistake in each, which it must find.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agents import optional
from tests.depcheck import problems
from tests.helpers import without_packages

ROOT = Path(__file__).resolve().parent.parent


def test_every_import_is_declared_and_every_dependency_used() -> None:
    assert problems(ROOT) == []


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    """The project's sources and dependency lists, copied (no data, no results)."""
    dest = tmp_path / "project"
    ignore = shutil.ignore_patterns("__pycache__", "*.npz", "*.json", "*.safetensors", "data")
    for folder in ("agents", "crs_gym", "scripts", "tests", ".ci", "docsite"):
        shutil.copytree(ROOT / folder, dest / folder, ignore=ignore)
    for name in ("pyproject.toml", "mkdocs.yml"):
        shutil.copy(ROOT / name, dest / name)
    assert problems(dest) == []
    return dest


def test_an_undeclared_import_is_found(copy: Path) -> None:
    (copy / "crs_gym" / "newmod.py").write_text("def f():\n    import yaml\n    return yaml\n")
    assert problems(copy) == [
        "crs_gym/newmod.py:2: imports yaml (distribution 'pyyaml'), which no dependency list "
        "it may use declares"
    ]


def test_an_extra_package_imported_directly_is_found(copy: Path) -> None:
    calibrate = copy / "agents" / "experiments" / "calibrate.py"
    text = calibrate.read_text()
    assert 'cma = require("cma", "crs-gym calibrate")' in text
    calibrate.write_text(text.replace('cma = require("cma", "crs-gym calibrate")', "import cma"))
    (found,) = problems(copy)
    assert found.startswith("agents/experiments/calibrate.py:")
    assert "imports cma directly; it comes with [calibrate]" in found


def test_a_dependency_missing_from_its_extra_is_found(copy: Path) -> None:
    pyproject = copy / "pyproject.toml"
    text = pyproject.read_text()
    pyproject.write_text(text.replace('calibrate = ["cma>=3.3"]', "calibrate = []"))
    assert problems(copy) == [
        "agents/optional.py: EXTRAS says 'cma' comes with [calibrate], which does not declare 'cma'"
    ]


def test_a_test_import_outside_the_test_command_extras_is_found(copy: Path) -> None:
    run = copy / ".ci" / "run"
    run.write_text(run.read_text().replace(".[rl,scale,calibrate,test]", ".[rl,calibrate,test]"))
    found = problems(copy)
    assert found and all("which no dependency list it may use declares" in f for f in found)
    assert any(f.startswith("tests/test_backends.py:") and "imports ray" in f for f in found)


def test_an_unused_dependency_is_found(copy: Path) -> None:
    pyproject = copy / "pyproject.toml"
    text = pyproject.read_text()
    numpy = '    "numpy>=1.24",\n'
    pyproject.write_text(text.replace(numpy, numpy + '    "requests>=2",\n'))
    assert problems(copy) == [
        "pyproject.toml: 'requests' is declared but nothing imports or runs it"
    ]


def test_require_names_the_extra_when_the_package_is_missing(monkeypatch) -> None:
    monkeypatch.setitem(optional.EXTRAS, "no_such_package_here", "calibrate")
    with pytest.raises(optional.MissingExtra) as err:
        optional.require("no_such_package_here.sub", "crs-gym calibrate")
    assert str(err.value) == (
        "crs-gym calibrate needs the 'no_such_package_here' package, which is not installed: "
        "pip install 'crs-gym[calibrate]' (or pip install -e '.[calibrate]' in a checkout)"
    )


def _cli_without(packages: tuple[str, ...], *args: str) -> subprocess.CompletedProcess[str]:
    code = without_packages(*packages) + (
        "from agents.experiments.cli import main\nraise SystemExit(main(sys.argv[1:]))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


@pytest.mark.parametrize(
    ("packages", "args", "extra"),
    [
        (("cma",), ["calibrate", "--out-plant", "{tmp}/p.json", "--out-report", "{tmp}/r.md"],
         "calibrate"),
        (("torch", "stable_baselines3"), ["train-residual", "--out", "{tmp}/policy"], "rl"),
        (("pandas",), ["sweep", "export", "{tmp}", "--csv", "{tmp}/all.csv"], "scale"),
    ],
)  # fmt: skip
def test_a_command_without_its_extra_says_so_in_one_line(
    tmp_path: Path, packages: tuple[str, ...], args: list[str], extra: str
) -> None:
    proc = _cli_without(packages, *(a.format(tmp=tmp_path) for a in args))
    assert proc.returncode == 1, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"crs-gym {args[0]}: error: ")
    assert f"pip install 'crs-gym[{extra}]'" in line
    assert not (tmp_path / "p.json").exists() and not (tmp_path / "all.csv").exists()
    assert not (tmp_path / "policy").exists()


def test_train_residual_help_needs_no_rl_extra() -> None:
    """The options come from the light TrainOptions: ``--help`` works without torch."""
    proc = _cli_without(("torch", "stable_baselines3"), "train-residual", "--help")
    assert proc.returncode == 0, proc.stderr
    assert "--learning-rate LEARNING_RATE" in proc.stdout and "Adam step size" in proc.stdout


@pytest.mark.parametrize(
    ("file", "used", "unused", "dist"),
    [("mkdocs.yml", "- mkdocstrings", "- autorefs", "mkdocstrings"),  # a docs plugin not loaded
     ("pyproject.toml", " -n 2", "", "pytest-xdist")],  # a pytest plugin whose option is gone
)  # fmt: skip
def test_a_plugin_its_configuration_does_not_use_is_found(
    copy: Path, file: str, used: str, unused: str, dist: str
) -> None:
    config = copy / file
    text = config.read_text()
    assert used in text
    config.write_text(text.replace(used, unused))
    unused_line = f"pyproject.toml: {dist!r} is declared but nothing imports or runs it"
    assert problems(copy) == [unused_line]
