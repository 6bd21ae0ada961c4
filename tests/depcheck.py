"""A static check of the project's third-party imports against ``pyproject.toml``.

Reads every ``.py`` file as text (nothing is imported or run) and reports, one line each:

- an import that no dependency list declares (the core ``dependencies`` for the packages, and
  for ``tests/`` also the extras the README's test command installs);
- a package of an extra imported directly outside the module that :data:`agents.optional.MODULES`
  assigns to that extra (elsewhere it must go through ``agents.optional.require``, which names
  the extra when the package is missing), or a project module of ``MODULES`` imported directly;
- ``agents.optional.EXTRAS`` naming an extra that does not declare the package;
- a declared dependency that nothing imports (or, for a command-line tool, that nothing runs;
  for a MkDocs theme or plugin, that ``mkdocs.yml`` does not name; for a pytest plugin, that
  pytest's ``addopts`` does not use).

The documentation tooling (``docsite/``) may import the core dependencies and the ``docs`` extra.

Imports under ``if TYPE_CHECKING:`` only need to be declared somewhere. The import name of a
distribution comes from the installed metadata (``pin`` provides ``pinocchio``); a name not
installed is taken to be its own distribution.
"""

from __future__ import annotations

import ast
import functools
import re
import sys
from collections.abc import Iterator
from importlib.metadata import packages_distributions
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: The project's own top-level packages, and the folders whose files are checked.
PACKAGES = ("agents", "crs_gym")
FOLDERS = (*PACKAGES, "scripts", "tests", "docsite")
#: The extra whose packages ``docsite/`` (the documentation build) may import.
DOCS_EXTRA = "docs"
#: Declared dependencies that are command-line tools: the command that must appear in the tests,
#: in ``.ci/`` or in ``scripts/`` for the tool to count as used (``scripts/mutation.py`` runs
#: ``python -m mutmut``).
TOOLS = {"ruff": "ruff", "import-linter": "lint-imports", "mypy": "mypy", "mkdocs": "mkdocs build",
         "mutmut": '"-m", "mutmut"'}  # fmt: skip
#: Declared dependencies that ``mkdocs.yml`` loads by name (the theme, a plugin), and the text
#: that must appear in it for them to count as used.
CONFIGURED = {"mkdocs-material": "name: material", "mkdocstrings": "- mkdocstrings"}
#: Declared pytest plugins, and the option that pytest's ``addopts`` in ``pyproject.toml`` must
#: give for them to count as used.
PYTEST_OPTIONS = {"pytest-xdist": "-n"}
#: Import names whose distribution's metadata does not list them (cmeel wheels install their
#: packages under a prefix that ``packages_distributions`` does not see).
PROVIDED_BY = {"pinocchio": "pin"}


def normalise(name: str) -> str:
    """A distribution name in PEP 503 form (``Stable_Baselines3`` -> ``stable-baselines3``)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def requirement_name(requirement: str) -> str:
    """The distribution a PEP 508 requirement names (``"tomli>=1.1; python_version<'3.11'"``)."""
    match = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", requirement)
    if match is None:
        raise ValueError(f"unreadable requirement {requirement!r} in pyproject.toml")
    return normalise(match.group(1))


@functools.cache
def _installed() -> dict[str, list[str]]:
    return packages_distributions()


def distribution_of(top: str) -> str:
    """The distribution that provides import name ``top``."""
    if top in PROVIDED_BY:
        return PROVIDED_BY[top]
    dists = _installed().get(top)
    return normalise(dists[0]) if dists else normalise(top)


def _literal(tree: ast.Module, name: str) -> dict[str, str]:
    for node in tree.body:
        if isinstance(node, ast.AnnAssign | ast.Assign):
            targets = [node.target] if isinstance(node, ast.AnnAssign) else node.targets
            if any(isinstance(t, ast.Name) and t.id == name for t in targets) and node.value:
                return dict(ast.literal_eval(node.value))
    raise ValueError(f"agents/optional.py defines no {name}")


def _imports(tree: ast.Module) -> Iterator[tuple[str, int, bool]]:
    """``(dotted module, line, under TYPE_CHECKING)`` of every absolute import in ``tree``."""

    def walk(node: ast.AST, typing_only: bool) -> Iterator[tuple[str, int, bool]]:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for grandchild in child.body:
                    yield from walk(ast.Module(body=[grandchild], type_ignores=[]), True)
                for grandchild in child.orelse:
                    yield from walk(ast.Module(body=[grandchild], type_ignores=[]), typing_only)
                continue
            if isinstance(child, ast.Import):
                for alias in child.names:
                    yield alias.name, child.lineno, typing_only
            elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                yield child.module, child.lineno, typing_only
            yield from walk(child, typing_only)

    yield from walk(tree, False)


def _required(tree: ast.Module) -> Iterator[tuple[str, int]]:
    """``(module, line)`` of every ``require("module", ...)`` call with a literal module."""
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name | ast.Attribute)
            and (node.func.id if isinstance(node.func, ast.Name) else node.func.attr) == "require"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            yield node.args[0].value, node.lineno


def _module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_command_extras(root: Path) -> set[str]:
    """The extras that the test command in ``.ci/run`` (the README's, word for word) installs."""
    match = re.search(
        r"TEST_CMD='[^']*pip install -e \"\.\[([^\]]*)\]\"", (root / ".ci/run").read_text()
    )
    if match is None:
        raise ValueError('.ci/run has no TEST_CMD with pip install -e ".[...]"')
    return {normalise(extra.strip()) for extra in match.group(1).split(",")}


def problems(root: Path) -> list[str]:
    """Every problem found in the project at ``root``, one line each (empty: all declared)."""
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    core = {requirement_name(r) for r in project.get("dependencies", [])}
    extras = {
        normalise(name): {requirement_name(r) for r in reqs}
        for name, reqs in project.get("optional-dependencies", {}).items()
    }
    optional_tree = ast.parse((root / "agents" / "optional.py").read_text())
    extra_of = _literal(optional_tree, "EXTRAS")
    module_extra = _literal(optional_tree, "MODULES")
    for_tests = core.union(*(extras.get(e, set()) for e in test_command_extras(root)))
    declared = core.union(*extras.values())
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    found: list[str] = []
    used: set[str] = set()
    for top, extra in extra_of.items():
        if distribution_of(top) not in extras.get(normalise(extra), set()):
            found.append(f"agents/optional.py: EXTRAS says {top!r} comes with [{extra}], "
                         f"which does not declare {distribution_of(top)!r}")  # fmt: skip
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*.py")):
            where = path.relative_to(root).as_posix()
            tree = ast.parse(path.read_text(), filename=where)
            module = _module_name(root, path)
            in_package = folder in PACKAGES
            for name, line in _required(tree):
                if name.split(".")[0] in extra_of:
                    used.add(distribution_of(name.split(".")[0]))
                elif in_package and name not in module_extra:
                    found.append(f"{where}:{line}: require({name!r}) names no optional package")
            for name, line, typing_only in _imports(tree):
                top = name.split(".")[0]
                if top in PACKAGES:
                    if in_package and name in module_extra and module_extra.get(module) is None:
                        needs = module_extra[name]
                        found.append(f"{where}:{line}: imports {name} directly; it needs "
                                     f"[{needs}]: use agents.optional.require")  # fmt: skip
                    continue
                if top in stdlib or top in ("tests", "scripts", "docsite"):
                    continue
                dist = distribution_of(top)
                used.add(dist)
                docs = core | extras.get(DOCS_EXTRA, set())
                allowed = {"tests": for_tests, "docsite": docs}.get(folder, core)
                if typing_only:
                    allowed = declared
                elif in_package and top in extra_of:
                    if module_extra.get(module) != extra_of[top]:
                        found.append(f"{where}:{line}: imports {top} directly; it comes with "
                                     f"[{extra_of[top]}]: use agents.optional.require")  # fmt: skip
                    continue
                if dist not in allowed:
                    found.append(f"{where}:{line}: imports {top} (distribution {dist!r}), "
                                 "which no dependency list it may use declares")  # fmt: skip
    runners = [p for folder in ("tests", "scripts") for p in (root / folder).rglob("*.py")]
    run_text = "\n".join(p.read_text() for p in runners)
    if (root / ".ci").is_dir():
        run_text += "\n".join(p.read_text() for p in (root / ".ci").iterdir() if p.is_file())
    mkdocs_yml = root / "mkdocs.yml"
    config_text = mkdocs_yml.read_text() if mkdocs_yml.is_file() else ""
    used |= {dist for dist, text in CONFIGURED.items() if text in config_text}
    pytest_options = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["pytest"]
    addopts = pytest_options["ini_options"].get("addopts", "").split()
    used |= {dist for dist, option in PYTEST_OPTIONS.items() if option in addopts}
    for dist in sorted(declared - used):
        command = TOOLS.get(dist)
        if command is None or command not in run_text:
            found.append(f"pyproject.toml: {dist!r} is declared but nothing imports or runs it")
    return found
