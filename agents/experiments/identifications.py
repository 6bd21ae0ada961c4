"""Which effects a fit to Table 1 frees: the bounded parameters of each identification.

An :class:`Identification` names the plant parameters :func:`agents.experiments.calibrate.calibrate`
fits, each a :class:`Bound` inside the typical range the ``literature`` preset documents for it,
and the per-joint PD gains (free in every identification: the paper does not state its gains).
:data:`IDENTIFICATIONS` holds the earlier default preset's (``friction``), the shipped ``paper``
preset's (``presliding``, chosen by the criterion of
:mod:`agents.experiments.paper.identifiability`) and the other alternatives of that
identifiability map; :data:`UNFITTED` the effects switched off one at a time at a fitted
point, which show how much of Table 1 each carries.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

JOINTS = ("waist", "shoulder", "elbow")


@dataclass(frozen=True)
class Bound:
    """One fitted parameter: its name, bounds and unit, what it is, and what it sets."""

    name: str
    low: float
    high: float
    unit: str
    meaning: str
    #: the plant parameter it sets (:data:`crs_gym.drivetrain.PARAMS`); None: a PD gain.
    parameter: str | None = None
    #: the joint it sets (0-based; a gain's joint too); None: one value for every joint.
    joint: int | None = None


def _per_joint(parameter: str, low: float, high: float, unit: str, meaning: str) -> list[Bound]:
    return [Bound(f"{parameter}_{j + 1}", low, high, unit, f"{meaning}, {name}", parameter, j)
            for j, name in enumerate(JOINTS)]  # fmt: skip


def _all_joints(parameter: str, low: float, high: float, unit: str, meaning: str) -> Bound:
    return Bound(parameter, low, high, unit, f"{meaning}, all joints", parameter)


#: The upper bound of the fitted gains (V/rad) by default; with the drive's 4 N m/V and the
#: joints' inertias (rotor included), gains from 25 to 800 V/rad are closed loops of about 1 to
#: 10 Hz, below the joints' first compliance mode (tens of Hz). The previous bound, 400 V/rad,
#: held the shoulder's gain on it with FF's shoulder error 17 % below Table 1's.
KP_MAX = 800.0
KP_MIN = 25.0


def gain_bounds(kp_max: float = KP_MAX) -> list[Bound]:
    """The per-joint position gains within ``[25, kp_max]`` V/rad, free in every identification
    (the paper does not state its gains).

    :raises ValueError: for a ``kp_max`` not above the lower bound.
    """
    if not (isinstance(kp_max, int | float) and KP_MIN < kp_max < np.inf):
        raise ValueError(f"kp_max={kp_max!r} must be a finite gain above {KP_MIN:g} V/rad")
    return [Bound(f"kp_{j + 1}", KP_MIN, float(kp_max), "V/rad",
                  f"position gain of FF's and CT's PD, {name}", None, j)
            for j, name in enumerate(JOINTS)]  # fmt: skip


#: The effects not fitted, each switched off (or the gain changed) in turn at the fitted point
#: (:attr:`Calibration.sensitivity`): label -> plant override or ``kd`` change.
UNFITTED: dict[str, dict[str, Any]] = {
    "rigid joints (stiffness 0)": {"stiffness": 0.0},
    "no compute delay": {"delay_steps": 0.0},
    "tanh Coulomb instead of LuGre": {"lugre_sigma0": 0.0},
    "no wave-generator ripple": {"ripple_amplitude": 0.0},
    "ideal amplifier (no lag, no gain error)": {"amp_bandwidth": 0.0, "gain_error": 0.0},
    "no amplifier lag": {"amp_bandwidth": 0.0},
    "no thermal drift": {"temp_coeff": 0.0},
    "kd 10 instead of 4 V s/rad": {"kd": 10.0},
}


@dataclass(frozen=True)
class Identification:
    """One choice of free effects for the fit to Table 1.

    :param name: file-safe name (``presliding``).
    :param meaning: which effects carry Table 1, and whether a ``(q, q̇, q̈)`` map can represent
        them.
    :param effects: the plant parameters fitted (:meth:`bounds` adds the gains); a per-joint
        parameter is bounded on all three joints.
    :param memory: the :data:`UNFITTED` label that switches off the part of this
        identification a ``(q, q̇, q̈)`` map cannot represent ("" if none): the report's row for
        it is that part's share of Table 1.
    :raises ValueError: for an effect without a plant parameter, a per-joint parameter not
        bounded on every joint, or an unknown ``memory``.
    """

    name: str
    meaning: str
    effects: tuple[Bound, ...]
    memory: str = ""

    def __post_init__(self) -> None:
        joints: dict[str, set[int | None]] = {}
        for b in self.effects:
            if b.parameter is None:
                raise ValueError(f"{self.name}: effect {b.name} names no plant parameter")
            joints.setdefault(b.parameter, set()).add(b.joint)
        for parameter, js in joints.items():
            if js != {None} and js != {0, 1, 2}:
                raise ValueError(f"{self.name}: {parameter} must be bounded as one value or "
                                 f"on joints 0, 1, 2, not {sorted(map(str, js))}")  # fmt: skip
        if self.memory and self.memory not in UNFITTED:
            raise ValueError(f"{self.name}: memory={self.memory!r} is not one of {list(UNFITTED)}")

    def bounds(self, kp_max: float = KP_MAX) -> tuple[Bound, ...]:
        """The fitted parameters: :attr:`effects`, then the gains (:func:`gain_bounds`)."""
        return (*self.effects, *gain_bounds(kp_max))

    @property
    def parameters(self) -> tuple[str, ...]:
        """The plant parameters fitted, in order."""
        return tuple(dict.fromkeys(str(b.parameter) for b in self.effects))


_DEAD_ZONE = _all_joints("brush_drop", 0.3, 2.0, "V", "brush drop / amplifier dead zone")
_LOSS = _all_joints("load_loss", 0.1, 0.4, "-", "transmission loss (1 - efficiency)")
_COULOMB = tuple(_per_joint("joint_coulomb", 0.0, 10.0, "N m", "link-side Coulomb friction"))

#: The identifications, the earlier default preset's first. Every bound is the ``literature``
#: preset's typical range of its parameter or inside it (a test checks it); the gains are free
#: in each.
#: ``presliding``, ``compliance`` and ``thermal`` bound their effect to the large end of its
#: range, so that it carries a part of Table 1 or of the runs after it: the map asks what such a
#: plant predicts. Written, with the
#: fits' settings (``--start paper --sigma 0.15``), before any held-out run of the alternatives.
IDENTIFICATIONS: dict[str, Identification] = {
    i.name: i
    for i in (
        Identification(
            "friction",
            "link-side Coulomb friction per joint, dead zone and loss (the earlier default "
            "preset): functions of the velocity and the torque, which a (q, q̇, q̈) map can "
            "represent",
            (*_COULOMB, _DEAD_ZONE, _LOSS),
        ),
        Identification(
            "link-friction",
            "link-side Coulomb friction per joint alone, dead zone and loss at the literature "
            "values: a function of the velocity",
            _COULOMB,
        ),
        Identification(
            "presliding",
            "the friction set with LuGre friction at the motor large: bristle stiffness at the "
            "soft end of its typical range (pre-sliding angles of 3-10 mrad at the motor), "
            "break-away at least the literature's; its bristle state is a presliding memory a "
            "(q, q̇, q̈) map cannot represent",
            (
                *_COULOMB,
                _all_joints(
                    "lugre_sigma0", 3.0, 10.0, "N m/rad (motor)", "LuGre bristle stiffness"
                ),
                # sigma1 up to 0.04, not the typical 0.08: above 0.05 the 1 ms step is unstable
                _all_joints(
                    "lugre_sigma1", 0.005, 0.04, "N m s/rad (motor)", "LuGre bristle damping"
                ),
                _all_joints("stiction", 0.045, 0.06, "N m (motor)", "break-away friction"),
                _all_joints("stribeck_speed", 1.0, 50.0, "rad/s (motor)", "Stribeck speed"),
                _DEAD_ZONE,
                _LOSS,
            ),
            memory="tanh Coulomb instead of LuGre",
        ),
        Identification(
            "compliance",
            "the friction set with soft drives: each flexspline's stiffness at most the "
            "literature's softest joint's (6700 N m/rad), and its damping; the elastic mode's "
            "state is one a (q, q̇, q̈) map of the motor side cannot represent",
            (
                *_COULOMB,
                *_per_joint("stiffness", 3000.0, 6700.0, "N m/rad", "flexspline stiffness"),
                _all_joints("damping", 0.5, 30.0, "N m s/rad", "flexspline damping"),
                _DEAD_ZONE,
                _LOSS,
            ),
            memory="rigid joints (stiffness 0)",
        ),
        Identification(
            "amplifier",
            "the friction set with the servo amplifiers' gain error per joint and bandwidth "
            "free: the gain error is a static scale a map represents, the lag a state it "
            "cannot",
            (
                *_COULOMB,
                *_per_joint("gain_error", -0.1, 0.1, "-", "amplifier gain error"),
                _all_joints("amp_bandwidth", 100.0, 3000.0, "Hz", "amplifier bandwidth"),
                _DEAD_ZONE,
                _LOSS,
            ),
            memory="no amplifier lag",
        ),
        Identification(
            "thermal",
            "the friction set with the windings heating fast: thermal resistance 12-20 K/W and "
            "capacity 10-20 J/K (the literature's 8 and 40 excluded: the upper and lower ends "
            "of the typical ranges), a time constant of 120-400 s; the resistance drifts over "
            "the run, which a (q, q̇, q̈) map cannot represent",
            (
                *_COULOMB,
                _all_joints("thermal_resistance", 12.0, 20.0, "K/W", "winding thermal resistance"),
                _all_joints("thermal_capacity", 10.0, 20.0, "J/K", "winding thermal capacity"),
                _DEAD_ZONE,
                _LOSS,
            ),
            memory="no thermal drift",
        ),
    )
}
#: The identification ``crs-gym calibrate`` fits unless told otherwise, the smallest set (the
#: earlier default preset's); the shipped ``paper`` preset is the ``presliding`` one.
DEFAULT_IDENTIFICATION = "friction"


def identification(name: str) -> Identification:
    """The :data:`IDENTIFICATIONS` entry ``name``.

    :raises ValueError: for an unknown name, listing the known ones.
    """
    if name not in IDENTIFICATIONS:
        raise ValueError(f"identification={name!r} must be one of {list(IDENTIFICATIONS)}")
    return IDENTIFICATIONS[name]


def parameters(kp_max: float = KP_MAX, name: str = DEFAULT_IDENTIFICATION) -> tuple[Bound, ...]:
    """The fitted parameters of identification ``name`` (default ``friction``: link-side
    friction, dead zone and loss within the typical ranges the ``literature`` preset documents,
    and the per-joint gains within ``[25, kp_max]`` V/rad).

    :raises ValueError: for a ``kp_max`` not above the lower bound, or an unknown name.
    """
    return identification(name).bounds(kp_max)


#: The default fitted parameters (:func:`parameters` with :data:`KP_MAX`).
PARAMETERS: tuple[Bound, ...] = parameters()
