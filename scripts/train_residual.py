"""Train a residual policy: ``crs-gym train_residual`` (see its ``--help``)."""

from agents.experiments.commands.train_residual import main

if __name__ == "__main__":
    raise SystemExit(main())
