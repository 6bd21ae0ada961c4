"""Sweeps of runs: a thin wrapper of ``crs-gym sweep`` (see its --help)."""

from agents.experiments.commands.sweep import main

if __name__ == "__main__":
    raise SystemExit(main())
