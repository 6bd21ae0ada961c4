"""The observation's layout: what the env writes and a controller reads, with no simulator.

Both sides of the interface import this module; it needs only the standard library, so a
controller reading ``OBS_SLICES`` loads neither PyBullet nor Pinocchio.
"""

from __future__ import annotations

#: Number of actuated joints (waist, shoulder, elbow).
N_JOINTS = 3
#: Observation layout: name -> slice of the flat observation vector.
OBS_SLICES: dict[str, slice] = {
    "q": slice(0, 3),
    "qd": slice(3, 6),
    "q_d": slice(6, 9),
    "qd_d": slice(9, 12),
    "qdd_d": slice(12, 15),
}
#: Length of the flat observation vector.
OBS_DIM = 15
