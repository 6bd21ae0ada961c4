"""The project's structure, enforced: layered imports (import-linter contracts in
``pyproject.toml``), the no-truth rule for controllers, file sizes, and a self-contained repo."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("agents", "crs_gym")


def _lint(root: Path) -> subprocess.CompletedProcess[str]:
    """``lint-imports`` on the packages under ``root`` (a fresh process, no cache)."""
    code = (
        "from importlinter.cli import lint_imports; raise SystemExit(lint_imports(no_cache=True))"
    )
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "COLUMNS": "300"},
        capture_output=True,
        text=True,
        timeout=300,
    )


def _copy_tree(dest: Path) -> None:
    """The packages' Python files and the contracts, copied to ``dest``."""
    shutil.copy(ROOT / "pyproject.toml", dest)
    for package in PACKAGES:
        for src in (ROOT / package).rglob("*.py"):
            target = dest / src.relative_to(ROOT)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(src, target)


def test_every_import_contract_holds() -> None:
    proc = _lint(ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 broken" in proc.stdout


@pytest.mark.parametrize(
    ("module", "bad_import", "contract"),
    [
        ("agents/pd.py", "import crs_gym.plant", "never import the plant"),
        ("agents/ct.py", "from crs_gym.motor import A460_MOTOR", "never import the plant"),
        ("agents/lwpr/params.py", "import agents.base", "knows nothing of robots"),
        ("crs_gym/sensors.py", "import agents.pd", "knows nothing of the controllers"),
        ("agents/base.py", "import agents.lwpr_ff", "nothing imports upward"),
    ],
)
def test_the_contracts_catch_a_forbidden_import(
    tmp_path: Path, module: str, bad_import: str, contract: str
) -> None:
    _copy_tree(tmp_path)
    path = tmp_path / module
    path.write_text(path.read_text() + f"\n{bad_import}  # injected by the test\n")
    proc = _lint(tmp_path)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    broken = [line for line in proc.stdout.splitlines() if line.endswith("BROKEN")]
    assert any(contract in line for line in broken), proc.stdout


def _source_files() -> list[Path]:
    return [p for pkg in (*PACKAGES, "scripts") for p in sorted((ROOT / pkg).rglob("*.py"))]


def test_no_module_is_over_400_lines_without_saying_why() -> None:
    long = []
    for path in _source_files():
        text = path.read_text()
        if text.count("\n") > 400 and "Longer than 400 lines because" not in text[:4000]:
            long.append(f"{path.relative_to(ROOT)}: {text.count(chr(10))} lines")
    assert not long, long


# Documents a reader of the repository does not have, and one machine's absolute paths.
_OUTSIDE = re.compile(
    r"DESIGN\.md|STYLE\.md|/work/|\bthe brief\b|lwpr_reference/cbench|\.\./shared"
    r"|\bthe issue\b|\(issue\b|\bissue \d|this 2-core machine",
    re.IGNORECASE,
)


def test_code_and_docs_cite_nothing_outside_the_repo() -> None:
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    hits = []
    for name in tracked:
        if not name.endswith((".py", ".md", ".toml", ".json", ".urdf", ".txt")) or name.startswith(
            "tests/test_layers.py"
        ):
            continue
        for n, line in enumerate((ROOT / name).read_text(errors="replace").splitlines(), 1):
            if _OUTSIDE.search(line):
                hits.append(f"{name}:{n}: {line.strip()[:100]}")
    assert not hits, "\n".join(hits)
