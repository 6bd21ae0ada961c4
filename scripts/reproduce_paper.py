"""Reproduce the paper's experiments: a thin wrapper of ``crs-gym reproduce`` (see its --help)."""

from agents.experiments.commands.reproduce import main

if __name__ == "__main__":
    raise SystemExit(main())
