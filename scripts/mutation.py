"""Mutation testing, one module at a time against its own tests (mutmut 3).

    python scripts/mutation.py agents/files.py            # one module
    python scripts/mutation.py                            # every module, one after the other

Each module listed in ``[tool.crs-gym.mutation]`` of ``pyproject.toml`` runs in a folder of its
own, ``.mutation/<module>/``, that links the packages and tests and holds a ``pyproject.toml``
whose ``[tool.mutmut]`` section (the shared settings) mutates that module alone and selects
its test files. The run is niced (``nice -n 10``), with ``NUMBA_DISABLE_JIT=1`` so that no
mutant waits for a compilation (unless the module's entry says ``jit = true``: tests that build
an LWPR model need numba), and stopped after ``--max-minutes``. It prints the module's row
of the README's table: mutants, killed (a timeout counts as killed, as mutmut counts it),
equivalent (surviving mutants listed with a reason in ``tests/mutation_equivalents.toml``) and
the kill rate ``killed / (mutants - equivalent)`` (a run stopped early says how many it ran;
the rest count as survivors; ``--resume`` goes on with it), and lists the other survivors
(``mutmut show NAME`` in the module's folder prints one).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / ".mutation"
EQUIVALENTS = ROOT / "tests" / "mutation_equivalents.toml"
#: What a module's folder links to (mutmut copies the sources, the tests and ``urdf/`` from
#: there into its ``mutants/`` folder).
LINKED = ("agents", "crs_gym", "tests", "urdf")
_SECTION = re.compile(r"^\[", re.MULTILINE)


def modules(config: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The mutated modules, each with its ``tests`` and whether it needs numba's ``jit``, from
    ``[tool.crs-gym.mutation]``."""
    return {
        module: {"tests": list(entry["tests"]), "jit": bool(entry.get("jit", False))}
        for module, entry in config["tool"]["crs-gym"]["mutation"].items()
    }


def _toml_value(value: object) -> str:
    # The shared settings are strings, numbers, booleans and lists of strings: JSON spells
    # them as TOML does.
    return json.dumps(value)


def module_pyproject(text: str, config: dict[str, Any], module: str, tests: list[str]) -> str:
    """The repository's ``pyproject.toml`` with its mutation sections replaced by one module's."""
    kept = []
    for part in _SECTION.split(text):
        header = part.split("]", 1)[0]
        if header not in ("tool.mutmut", "tool.crs-gym.mutation"):
            kept.append(part)
    settings = dict(config["tool"]["mutmut"])
    settings["only_mutate"] = [module]
    settings["pytest_add_cli_args_test_selection"] = list(tests)
    lines = [f"{key} = {_toml_value(value)}" for key, value in settings.items()]
    return "[".join(kept).rstrip() + "\n\n[tool.mutmut]\n" + "\n".join(lines) + "\n"


def equivalents(module: str) -> dict[str, str]:
    """The module's mutants judged equivalent: mutant name -> reason."""
    if not EQUIVALENTS.exists():
        return {}
    table = tomllib.loads(EQUIVALENTS.read_text()).get(module, {})
    return {str(name): str(reason) for name, reason in table.items()}


def _mutmut(work: Path, *args: str, jit: bool, timeout: float) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(work)}
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    return subprocess.run(
        ["nice", "-n", "10", sys.executable, "-m", "mutmut", *args],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def run_module(
    module: str,
    tests: list[str],
    jit: bool,
    max_children: int,
    max_minutes: float,
    resume: bool = False,
) -> dict[str, Any]:
    """Run one module's mutants in a fresh folder (or, with ``resume``, go on in the folder of
    a run that was stopped: mutmut runs the mutants without a result; after a change to the
    module or its tests, start afresh); its counts and its survivors."""
    text = (ROOT / "pyproject.toml").read_text()
    config = tomllib.loads(text)
    work = WORK / module.replace("/", "_").removesuffix(".py")
    if not (resume and work.exists()):
        if work.exists():
            shutil.rmtree(work)
        work.mkdir(parents=True)
        for name in LINKED:
            (work / name).symlink_to(ROOT / name, target_is_directory=True)
    (work / "pyproject.toml").write_text(module_pyproject(text, config, module, tests))
    try:
        proc = _mutmut(
            work, "run", "--max-children", str(max_children), jit=jit, timeout=max_minutes * 60
        )
        (work / "run.log").write_text(proc.stdout + proc.stderr)
    except subprocess.TimeoutExpired:
        print(f"{module}: stopped after {max_minutes:g} min; counts so far", file=sys.stderr)
    _mutmut(work, "export-cicd-stats", jit=jit, timeout=120.0)
    stats = json.loads((work / "mutants" / "mutmut-cicd-stats.json").read_text())
    listed = _mutmut(work, "results", jit=jit, timeout=120.0).stdout
    survived = re.findall(r"^\s*(\S+): survived$", listed, re.MULTILINE)
    known = equivalents(module)
    stale = sorted(set(known) - set(survived))
    if stale:
        print(f"{module}: listed as equivalent but not surviving: {stale}", file=sys.stderr)
    n = int(stats["total"]) - int(stats["skipped"])
    killed = int(stats["killed"]) + int(stats["timeout"])
    outcomes = ("killed", "timeout", "survived", "no_tests", "suspicious", "segfault")
    tested = sum(int(stats.get(k, 0)) for k in outcomes)
    equivalent = len(set(known) & set(survived))
    return {
        "module": module,
        "mutants": n,
        "killed": killed,
        "equivalent": equivalent,
        "rate": killed / (n - equivalent) if n > equivalent else float("nan"),
        "tested": tested,
        "survivors": [s for s in survived if s not in known],
        "other": {k: stats[k] for k in ("no_tests", "suspicious", "segfault") if stats.get(k)},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("module", nargs="*", help="modules to mutate (default: all listed)")
    parser.add_argument("--max-children", type=int, default=1, help="parallel mutants")
    parser.add_argument("--max-minutes", type=float, default=15.0, help="per module")
    parser.add_argument(
        "--resume", action="store_true", help="go on with a stopped run in its folder"
    )
    args = parser.parse_args(argv)
    table = modules(tomllib.loads((ROOT / "pyproject.toml").read_text()))
    unknown = sorted(set(args.module) - set(table))
    if unknown:
        parser.error(f"modules {unknown} are not in [tool.crs-gym.mutation]: {sorted(table)}")
    print("| module | mutants | killed | equivalent | rate |\n|---|---:|---:|---:|---:|")
    for module in args.module or list(table):
        entry = table[module]
        row = run_module(
            module, entry["tests"], entry["jit"], args.max_children, args.max_minutes, args.resume
        )
        partial = "" if row["tested"] == row["mutants"] else f" ({row['tested']} run)"
        print(
            f"| `{module}` | {row['mutants']}{partial} | {row['killed']} | {row['equivalent']} "
            f"| {row['rate']:.0%} |",
            flush=True,
        )
        for name in row["survivors"]:
            print(f"    survived: {name}", file=sys.stderr)
        if row["other"]:
            print(f"    also: {row['other']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
