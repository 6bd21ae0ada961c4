"""Speed benchmark of the LWPR library: ``crs-gym benchmark lwpr`` (see its ``--help``)."""

from agents.experiments.commands.bench_lwpr import main

if __name__ == "__main__":
    raise SystemExit(main())
