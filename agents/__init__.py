"""Controllers for the CRS A460 gym: PD, FF, CT, LWPR-FF and a residual RL policy."""
