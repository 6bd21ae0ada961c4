"""Cross benchmarks of the LWPR library: ``crs-gym lwpr-cross`` (see its ``--help``)."""

from agents.experiments.commands.lwpr_cross import main

if __name__ == "__main__":
    raise SystemExit(main())
