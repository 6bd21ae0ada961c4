"""Benchmarks of the LWPR library: reference data sets, test maps, accuracy and speed.

- :mod:`.data`: the reference data sets and traces (``tests/data/lwpr`` of the repository),
  training on them in their presentation order, nMSE;
- :mod:`.maps`: a smooth 9-input, 3-output map with the structure of inverse dynamics;
- :mod:`.cross`: the cross benchmarks (2-D, 20-D, 25-D) against the reference results;
- :mod:`.speed`: update and prediction rates, optionally side by side with the reference C
  library.

The command-line front ends are ``crs-gym lwpr-cross`` and ``crs-gym benchmark lwpr``.
"""
