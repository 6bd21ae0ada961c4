"""Packages that only some commands need, each provided by one extra of ``pyproject.toml``.

Code that needs one imports it through :func:`require`, which answers a missing package with
one line naming the extra that provides it (``pip install 'crs-gym[calibrate]'``) instead of a
``ModuleNotFoundError`` traceback. ``tests/test_dependencies.py`` checks that every import of
these packages in the project goes through here, and that :data:`EXTRAS` names the extras that
``pyproject.toml`` declares them in.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: import name -> the extra of ``pyproject.toml`` that installs it.
EXTRAS: dict[str, str] = {
    "cma": "calibrate",
    "pandas": "scale",
    "pyarrow": "scale",
    "ray": "scale",
    "stable_baselines3": "rl",
    "torch": "rl",
}

#: project module -> the extra whose packages it imports at its top (only these may).
MODULES: dict[str, str] = {
    "agents.experiments.train_residual": "rl",
}


class MissingExtra(ImportError):
    """An optional package is not installed; the message names the extra to install."""


def require(module: str, purpose: str) -> ModuleType:
    """Import ``module``: an optional package (its top level in :data:`EXTRAS`) or a project
    module that needs one (in :data:`MODULES`).

    :param module: e.g. ``"cma"``, ``"pyarrow.parquet"`` or ``"agents.experiments.train_residual"``.
    :param purpose: what needs it, for the message (e.g. ``"crs-gym calibrate"``).
    :raises MissingExtra: when a package of the module's extra is not installed.
    :raises KeyError: when ``module`` is in neither table (a programming error).
    """
    extra = MODULES[module] if module in MODULES else EXTRAS[module.split(".", 1)[0]]
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        missing = (err.name or "").split(".", 1)[0]
        if EXTRAS.get(missing) != extra:
            raise  # not a package of this extra: not ours to explain
        raise MissingExtra(
            f"{purpose} needs the {missing!r} package, which is not installed: "
            f"pip install 'crs-gym[{extra}]' (or pip install -e '.[{extra}]' in a checkout)"
        ) from None
