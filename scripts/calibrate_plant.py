"""``crs-gym calibrate`` from a checkout: see :mod:`agents.experiments.commands.calibrate`."""

from agents.experiments.commands.calibrate import main

if __name__ == "__main__":
    raise SystemExit(main())
