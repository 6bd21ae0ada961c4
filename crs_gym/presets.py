"""Plant presets: the drivetrain parameters of :mod:`crs_gym.drivetrain` from data files.

A preset is a JSON file (no code runs on load) of the form::

    {"name": ..., "calibrated": false, "description": ...,
     "parameters": {"stiffness": {"value": [1e4, 1.3e4, 6.7e3], "unit": ..., "typical": [lo, hi],
                                  "source": ...}, ...}}

with every parameter's origin beside it. Shipped presets live in ``crs_gym/data/plants``:
``ideal`` (every effect off: the drive of :mod:`crs_gym.motor` alone), ``literature`` (typical
literature values for a harmonic-drive DC-servo arm like the paper's, uncalibrated) and
``paper`` (the literature preset with friction, dead zone and loss fitted to the paper's
Table 1 by ``crs-gym calibrate``, with the PD gains chosen with it in its ``gains`` entry).
A plant is given as a preset name, a path to such a file, or a mapping ``{"base": "paper",
"stiffness": 5e3, ...}`` (``base`` defaults to ``ideal``); a file may name a ``base`` too and
then needs to list only what it changes. The ``gains`` entry is for the experiments
(:mod:`agents.experiments`): the controllers never read a plant file. Files are read by
:func:`read_plant_file` within the bounds of :mod:`crs_gym.datafile`.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from crs_gym.datafile import check_float, read_json
from crs_gym.drivetrain import PARAMS

#: The shipped presets.
PRESETS = ("ideal", "literature", "paper")
#: The env's plant when none is given.
DEFAULT_PRESET = "paper"
_NONNEGATIVE = set(PARAMS) - {"ripple_phase", "gain_error"}


def preset_path(name: str) -> Path:
    """The data file of a shipped preset.

    :raises ValueError: for a name not in :data:`PRESETS`.
    """
    if name not in PRESETS:
        raise ValueError(f"plant={name!r} is not a preset: choose one of {list(PRESETS)} or give a "
                         "mapping or the path of a .json file")  # fmt: skip
    return Path(str(resources.files("crs_gym") / "data" / "plants" / f"{name}.json"))


def read_plant_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The whole document of a plant file, read within bounds
    (:func:`crs_gym.datafile.read_json`), checked to be an object with ``parameters``.

    :raises FileNotFoundError: when it does not exist.
    :raises ValueError: naming the file and what is wrong.
    """
    doc = read_json(path, "plant file")
    if not isinstance(doc, dict) or not isinstance(doc.get("parameters"), dict):
        raise ValueError(f"plant file {str(path)!r} must hold an object with 'parameters'")
    return doc


def _read(path: Path) -> dict[str, Any]:
    where = f"plant file {str(path)!r}"
    doc = read_plant_file(path)
    values: dict[str, Any] = {}
    for key, entry in doc["parameters"].items():
        value = entry.get("value", entry) if isinstance(entry, dict) else entry
        items = value if isinstance(value, list) else [value]
        for i, v in enumerate(items):
            check_float(where, f"parameters.{key}[{i}]", v)  # a number, or a list of them
        values[key] = value
    if "base" in doc:
        values["base"] = doc["base"]
    return values


def _per_joint(name: str, value: Any, n: int) -> NDArray[np.float64]:
    items = value if isinstance(value, (list, tuple, np.ndarray)) else [value]
    for v in items:
        if isinstance(v, (bool, np.bool_)) or not isinstance(
            v, (int, float, np.integer, np.floating)
        ):
            raise TypeError(f"plant parameter {name}={value!r} must be a number or {n} numbers")
    arr = np.asarray(items, dtype=np.float64)
    if arr.shape not in ((1,), (n,)):
        raise ValueError(f"plant parameter {name}={value!r} must be one number or {n} numbers")
    return np.broadcast_to(arr, (n,)).copy()


def _check_ranges(values: dict[str, NDArray[np.float64]]) -> None:
    def bad(name: str, expected: str) -> ValueError:
        return ValueError(f"plant parameter {name}={values[name].tolist()} must be {expected}")

    for name, arr in values.items():
        if not np.all(np.isfinite(arr)):
            raise bad(name, "finite")
        if name in _NONNEGATIVE and np.any(arr < 0):
            raise bad(name, ">= 0")
    if np.any(values["gain_error"] <= -1):
        raise bad("gain_error", "> -1 (a relative error)")
    if np.any(values["load_loss"] >= 1):
        raise bad("load_loss", "< 1 (one less the efficiency)")
    if not np.all(np.isin(values["delay_steps"], (0.0, 1.0))):
        raise bad("delay_steps", "0 or 1")
    lugre = values["lugre_sigma0"] > 0
    for name in ("stiction", "stribeck_speed"):
        if np.any(lugre & (values[name] <= 0)):
            raise bad(name, "> 0 where lugre_sigma0 > 0")
    thermal = values["temp_coeff"] > 0
    for name in ("thermal_resistance", "thermal_capacity"):
        if np.any(thermal & (values[name] <= 0)):
            raise bad(name, "> 0 where temp_coeff > 0")


def load_plant(
    spec: str | os.PathLike[str] | Mapping[str, Any], n_joints: int = 3
) -> tuple[str, dict[str, NDArray[np.float64]]]:
    """The plant's name and its parameters (name -> per-joint values, all of :data:`PARAMS`).

    :param spec: a preset name, a path to a preset-format ``.json`` file, or a mapping of
        parameters with an optional ``base`` preset.
    :raises TypeError: for a ``spec`` of another type or a non-numeric value.
    :raises ValueError: for an unknown preset or parameter (named, with the valid ones), or a
        value out of its range.
    :raises FileNotFoundError: for a path that does not exist.
    """
    if isinstance(spec, Mapping):
        label, given = "custom", dict(spec)
    elif isinstance(spec, os.PathLike) or (isinstance(spec, str) and spec.endswith(".json")):
        path = Path(spec)
        if not path.exists():
            raise FileNotFoundError(f"plant file {str(path)!r} does not exist")
        label, given = path.stem, _read(path)
    elif isinstance(spec, str):
        return spec, _read_preset(spec, n_joints)
    else:
        raise TypeError(f"plant={spec!r} must be a preset name, a path or a mapping, "
                        f"got {type(spec).__name__}")  # fmt: skip
    base = given.pop("base", "ideal")
    if not isinstance(base, str) or base not in PRESETS:
        raise ValueError(f"plant base={base!r} must be one of {list(PRESETS)}")
    unknown = sorted(set(given) - set(PARAMS))
    if unknown:
        raise ValueError(f"unknown plant parameter(s) {unknown}; valid: {sorted(PARAMS)}")
    values = _read_preset(base, n_joints)
    values.update({name: _per_joint(name, v, n_joints) for name, v in given.items()})
    _check_ranges(values)
    return label, values


def _read_preset(name: str, n_joints: int) -> dict[str, NDArray[np.float64]]:
    given = _read(preset_path(name))
    missing = sorted(set(PARAMS) - set(given))
    unknown = sorted(set(given) - set(PARAMS))
    if missing or unknown:
        raise ValueError(f"preset {name!r}: missing {missing}, unknown {unknown}")
    values = {key: _per_joint(key, given[key], n_joints) for key in PARAMS}
    _check_ranges(values)
    return values


def is_ideal(values: Mapping[str, NDArray[np.float64]]) -> bool:
    """True when every effect is off, so the plant is :mod:`crs_gym.motor`'s drive alone."""
    return all(not np.any(values[name]) for name in PARAMS if name != "ripple_phase")


def plant_digest(spec: str | os.PathLike[str] | Mapping[str, Any], n_joints: int = 3) -> str:
    """SHA-256 (hex) of a plant's resolved parameters (:func:`load_plant`): every name of
    :data:`PARAMS` in order, its per-joint values as little-endian float64.

    Two plants with this digest equal simulate alike whatever their names; a preset whose
    file was edited (re-fitted, say) gets a new one, so a policy trained on the old file can
    tell (:mod:`agents.residual`).
    """
    _, values = load_plant(spec, n_joints)
    digest = hashlib.sha256()
    for name in PARAMS:
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(values[name], dtype="<f8").tobytes())
    return digest.hexdigest()
