"""The README's commands are the ones CI and the scripts really use."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _bash_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", text, flags=re.DOTALL)


def test_ci_runs_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text()
    commands = [line for block in _bash_blocks(readme) for line in block.splitlines()
                if line.startswith("pip install")]  # fmt: skip
    assert len(commands) == 2, "the README has exactly two set-up commands"
    main_job, tests = commands
    assert "reproduce_paper.py --quick" in main_job
    ci = (ROOT / ".ci" / "run").read_text()
    assert f"TEST_CMD='{tests}'" in ci
    assert tests.endswith("python -m pytest")
