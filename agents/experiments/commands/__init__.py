"""The ``crs-gym`` command's subcommands, one module each.

Every module here defines ``main(argv: Sequence[str] | None = None) -> int`` and a module
docstring whose first line is its one-line help. :mod:`agents.experiments.cli` lists them in
:data:`agents.experiments.cli.COMMANDS` and imports a module only when its command runs, so
``crs-gym --help`` stays fast. The scripts in ``scripts/`` are two-line wrappers around them.
"""
