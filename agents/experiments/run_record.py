"""The JSON of a run record (``OUT/runs/<name>.json``), read back field by field.

A record is written by :func:`agents.experiments.sweep.save_record` and read by ``--resume``
and by ``crs-gym babbling-model``. :func:`read_record` reads it within the bounds of
:mod:`crs_gym.datafile` and checks every field those readers use, so a record that is not one
(``[]``, a string, a truncated or edited file) is one ``ValueError`` naming the file and the
field, and its env id is a registered ``crs_gym`` one (never Gymnasium's ``module:`` form).
"""

from __future__ import annotations

import os
from typing import Any

from agents.experiments.env_ids import check_env_id
from agents.files import check_name
from crs_gym.datafile import (
    check_float,
    check_int,
    field_float,
    field_int,
    field_list,
    field_mapping,
    field_str,
    read_json,
)

__all__ = ["RECORD_FORMAT", "RECORD_VERSION", "read_record"]

RECORD_FORMAT = "crs-gym run record"
RECORD_VERSION = 1
#: The most cycles a record may hold (a long study runs 50; the paper's runs 20).
MAX_CYCLES = 100_000
_NUMBERS = {"rms_joint_deg": 3, "rms_task_mm": 3}


def _numbers(where: str, doc: dict[str, Any], name: str, n: int) -> None:
    values = field_list(where, doc, name)
    if len(values) != n:
        raise ValueError(f"{where}: field {name!r} must hold {n} numbers, holds {len(values)}")
    for i, v in enumerate(values):
        check_float(where, f"{name}[{i}]", v, 0.0)


def _cycle(where: str, cycle: Any) -> None:
    if not isinstance(cycle, dict):
        raise ValueError(f"{where} must be a mapping, got {type(cycle).__name__}")
    field_int(where, cycle, "cycle", -1, MAX_CYCLES)
    for name, n in _NUMBERS.items():
        _numbers(where, cycle, name, n)
        field_float(where, cycle, f"{name}_avg", 0.0)
    rfs = cycle.get("num_rfs", "(missing)")
    if rfs is not None:
        if not isinstance(rfs, list) or len(rfs) != 3:
            raise ValueError(f"{where}: field 'num_rfs'={rfs!r} must be null or 3 ints")
        for i, k in enumerate(rfs):
            check_int(where, f"num_rfs[{i}]", k)


def read_record(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The fields of the run record at ``path``, checked.

    Checked: ``format``, ``version``, ``key``, ``name`` and ``label`` (file-safe names),
    ``description`` (``env_id``, ``env_kwargs``, ``options``, ``cycles``), ``options``, ``run``
    (its ``cycles``, each with every metric, ``wall_time_s``, ``termination``) and ``trace``
    (null or a file-safe name of the record's folder).

    :raises FileNotFoundError: when ``path`` does not exist.
    :raises ValueError: naming the file and the first field that is wrong.
    """
    where = f"run record {str(path)!r}"
    doc = read_json(path, "run record")
    if not isinstance(doc, dict):
        raise ValueError(f"{where} must hold an object, got {type(doc).__name__}")
    if doc.get("format") != RECORD_FORMAT:
        raise ValueError(f"{where}: field 'format' is not {RECORD_FORMAT!r}")
    field_int(where, doc, "version", RECORD_VERSION, RECORD_VERSION)
    field_str(where, doc, "key")
    check_name(field_str(where, doc, "name"), f"{where}: field 'name'")
    check_name(field_str(where, doc, "label"), f"{where}: field 'label'")
    desc = field_mapping(where, doc, "description")
    check_env_id(desc.get("env_id"), f"{where}: field 'description.env_id'")
    field_mapping(f"{where}: field 'description'", desc, "env_kwargs")
    field_mapping(f"{where}: field 'description'", desc, "options")
    field_int(f"{where}: field 'description'", desc, "cycles", 1, MAX_CYCLES)
    field_mapping(where, doc, "options")
    run = field_mapping(where, doc, "run")
    cycles = field_list(f"{where}: field 'run'", run, "cycles")
    for i, cycle in enumerate(cycles):
        _cycle(f"{where}: field 'run.cycles[{i}]'", cycle)
    field_float(f"{where}: field 'run'", run, "wall_time_s", 0.0)
    termination = run.get("termination", "(missing)")
    if termination is not None and not isinstance(termination, str):
        raise ValueError(f"{where}: field 'run.termination' must be null or a string")
    trace = doc.get("trace", "(missing)")
    if trace is not None:
        check_name(trace, f"{where}: field 'trace'")
    return doc
