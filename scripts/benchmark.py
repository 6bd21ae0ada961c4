"""``crs-gym benchmark`` from a checkout: see :mod:`agents.experiments.commands.benchmark`."""

from agents.experiments.commands.benchmark import main

if __name__ == "__main__":
    raise SystemExit(main())
