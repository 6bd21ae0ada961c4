"""``crs-gym evaluate`` from a checkout: see :mod:`agents.experiments.commands.evaluate`."""

from agents.experiments.commands.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
