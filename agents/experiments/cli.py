"""The ``crs-gym`` console command: ``crs-gym COMMAND [options]``; ``crs-gym COMMAND -h``.

Each command is a module of :mod:`agents.experiments.commands`, imported only when it runs; a
command parses and checks its arguments before it imports the simulator or a learner, so every
``--help`` and every usage error is answered at once (``tests/test_cli_speed.py`` checks that
no ``--help`` imports numpy, torch, PyBullet or numba). Usage goes to stdout when asked for
(``--help``), to stderr with exit code 2 otherwise (no command, an unknown one).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Sequence

#: command name -> module under agents.experiments.commands, and its one-line help.
COMMANDS: dict[str, tuple[str, str]] = {
    "evaluate": ("evaluate", "run one agent on one env for N cycles, write per-cycle errors"),
    "babble": ("babble", "collect motor-babbling data for lwpr-ff init='mb'"),
    "babbling-model": ("babbling_model", "what motor babbling leaves in LWPR-FF's model"),
    "benchmark": ("benchmark", "speed of the env, the LWPR library and the agents"),
    "train-residual": ("train_residual", "train a residual RL policy over PD or FF (rl extra)"),
    "lwpr-cross": ("lwpr_cross", "LWPR cross benchmarks (2-D, 20-D, 25-D) against the C library"),
    "reproduce": ("reproduce", "reproduce the paper's tables and figures (Sec. 5.3)"),
    "sweep": ("sweep", "run a grid of runs on a local pool or Ray; plot and export the results"),
    "calibrate": ("calibrate", "fit the paper plant to Table 1 (FF and CT joint errors)"),
    "sensitivity": ("sensitivity", "the claims re-checked with one choice changed at a time"),
    "identifiability": ("identifiability", "the held-out claims on plants that each fit Table 1"),
}


def _usage() -> str:
    width = max(len(name) for name in COMMANDS)
    lines = [f"  {name:<{width}}  {help_}" for name, (_, help_) in COMMANDS.items()]
    return (
        "usage: crs-gym [--version] COMMAND [options]\n\ncommands:\n"
        + "\n".join(lines)
        + "\n\n'crs-gym COMMAND --help' lists a command's options."
    )


def version() -> str:
    """The version of the code that runs (:func:`agents.experiments.provenance.package_version`,
    which reads it without importing the simulator)."""
    from agents.experiments.provenance import package_version

    return package_version()


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to the command named first; no command or an unknown one exits with rc 2."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if args and args[0] == "--version":
        print(f"crs-gym {version()}")
        return 0
    if not args:
        print(_usage(), file=sys.stderr)
        print("crs-gym: error: no command given", file=sys.stderr)
        return 2
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"crs-gym: error: unknown command {name!r}; valid: {', '.join(COMMANDS)}",
              file=sys.stderr)  # fmt: skip
        return 2
    # before any command imports numba: the cache the tests share, keyed by the sources
    importlib.import_module("agents.experiments.kernels").use_project_cache()
    module = importlib.import_module(f"agents.experiments.commands.{COMMANDS[name][0]}")
    command_main: Callable[[Sequence[str]], int] = module.main
    return command_main(rest)


if __name__ == "__main__":
    raise SystemExit(main())
